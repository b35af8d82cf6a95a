"""Loaded before every test module: symgait first, so that numpy's BLAS kernels are the reference
runs' (``symgait.blas``) in this process and in the workers it starts."""

import symgait  # noqa: F401

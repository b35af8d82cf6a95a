"""The BLAS kernels the simulation's numbers depend on, pinned so that a run is the same on any x86-64 CPU.

numpy's OpenBLAS chooses its kernels for the CPU it is loaded on (DYNAMIC_ARCH). The kernels differ in
the order of their floating-point operations, so a dot product or an SVD can differ in the last bit
between an AVX2 and an AVX-512 machine. The simulation is chaotic: one bit of the start pose (its
rotation is an SVD, ``symgait.sim._placement``) makes another episode, and another evolution. Measured
on an AVX-512 Xeon, the hand-tuned CPG on the 10 held-out 30 s worlds of seed 100:

    OPENBLAS_CORETYPE=Haswell   0.041449 m/s   (the figure of every reference run in results/)
    OPENBLAS_CORETYPE=SkylakeX  0.042092 m/s   (that machine's own choice)
    OPENBLAS_CORETYPE=Prescott  0.041734 m/s

So ``import symgait`` asks OpenBLAS for its Haswell kernels (AVX2 and FMA), those of the machines the
reference runs were made on, unless numpy is already loaded, the user set ``OPENBLAS_CORETYPE``, or the
CPU lacks AVX2 or FMA. ``blas_core()`` says which kernels are in use; a run records it (run.json), and
``check_blas()`` warns once when they are not the reference ones.
"""

from __future__ import annotations

import os
import sys
import warnings

__all__ = ["REFERENCE_CORE", "pin_blas", "blas_core", "check_blas", "BlasWarning"]

REFERENCE_CORE = "Haswell"
_NEEDED_FLAGS = ("avx2", "fma")


class BlasWarning(RuntimeWarning):
    """The BLAS kernels are not the reference runs': figures differ from results/ in the last bits."""


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.partition(":")[2].split())
    except OSError:
        pass
    return set()


def pin_blas() -> bool:
    """Ask OpenBLAS for the reference kernels; True if OPENBLAS_CORETYPE was set here."""
    if "numpy" in sys.modules or os.environ.get("OPENBLAS_CORETYPE"):
        return False  # too late (the kernels are chosen at load), or the user's choice
    if not set(_NEEDED_FLAGS) <= _cpu_flags():
        return False  # the Haswell kernels would be illegal instructions here
    os.environ["OPENBLAS_CORETYPE"] = REFERENCE_CORE
    return True


_core: list = []


def blas_core() -> str | None:
    """The kernel set of numpy's OpenBLAS (e.g. ``"Haswell"``), or None if numpy uses another BLAS."""
    if not _core:
        import numpy  # noqa: F401 - its BLAS must be loaded to be seen
        from threadpoolctl import threadpool_info

        found = [i.get("architecture") for i in threadpool_info() if i.get("internal_api") == "openblas"]
        _core.append(found[0] if found else None)
    return _core[0]


_warned: list = []


def check_blas() -> str | None:
    """``blas_core()``, warning once if it is not ``REFERENCE_CORE``."""
    core = blas_core()
    if core != REFERENCE_CORE and not _warned:
        _warned.append(core)
        warnings.warn(f"numpy's BLAS runs the {core or 'non-OpenBLAS'} kernels, not the {REFERENCE_CORE} ones of "
                      f"the reference runs: episodes differ from results/ in the last bits, and so do evolutions; "
                      f"import symgait before numpy, or set OPENBLAS_CORETYPE={REFERENCE_CORE} (needs AVX2 and FMA)",
                      BlasWarning, stacklevel=2)
    return core

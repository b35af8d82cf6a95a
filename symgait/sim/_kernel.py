"""The compiled servo law (``_servo.c``), loaded through ctypes and built on first use.

It computes what ``MX28Actuators.apply`` computes, bit for bit (``tests/test_actuator.py`` checks
both on the same inputs), for a quarter of the numpy law's cost per physics step (DART's own calls
included): on 26-vectors numpy's per-call overhead is the cost. Where no C compiler is, or the build
fails, the numpy law runs instead, with a warning: slower, the same results.
"""

from __future__ import annotations

import ctypes
import os
import tempfile
import warnings
from pathlib import Path

from symgait import ccompile

__all__ = ["ServoState", "servo_functions"]

_SOURCE = Path(__file__).with_name("_servo.c")
_c_double, _c_long, _ptr = ctypes.c_double, ctypes.c_long, ctypes.c_void_p


class ServoState(ctypes.Structure):
    """``mx28_servo`` of ``_servo.c``: the buffers (numpy arrays' addresses) and constants of the law."""

    _fields_ = [("n", _c_long), ("goal", _ptr), ("omega", _ptr), ("stall", _ptr), ("gain", _ptr),
                ("coulomb", _ptr), ("half_play", _c_double), ("res", _c_double), ("inv_res", _c_double),
                ("inv_omega_s", _c_double), ("force", _ptr), ("duty", _ptr), ("q_log", _ptr),
                ("force_log", _ptr), ("duty_log", _ptr), ("damping", _ptr), ("no_load_speed", _c_double),
                ("scratch", _ptr)]


_function = None
_tried = False


def servo_functions():
    """``(mx28_apply_row(state*, row), mx28_period(state*, steps, dt, out*))``, or None where they
    cannot be built (a warning says why, once per process)."""
    global _function, _tried
    if not _tried:
        _tried = True
        try:
            try:
                path = ccompile.compile_shared_library([_SOURCE], cache=ccompile.cache_root() / "kernels")
            except ccompile.CacheNotWritable:   # a read-only home: the system's temporary directory
                path = ccompile.compile_shared_library(
                    [_SOURCE], cache=Path(tempfile.gettempdir()) / f"symgait-kernels-{os.getuid()}")
            library = ctypes.CDLL(str(path))
            apply_row, period = library.mx28_apply_row, library.mx28_period
        except (ccompile.CBuildError, OSError, AttributeError) as exc:
            warnings.warn(f"symgait: the compiled servo law is unavailable ({exc}); the numpy law runs "
                          "instead (the same results, slower)", RuntimeWarning, stacklevel=2)
        else:
            apply_row.restype = period.restype = None
            apply_row.argtypes = (ctypes.c_void_p, ctypes.c_long)
            period.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_double, ctypes.c_void_p)
            _function = apply_row, period
    return _function

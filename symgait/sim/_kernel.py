"""The compiled servo law (``_servo.c``) and control-period stepper (``_stepper.c``), loaded through
ctypes and built on first use.

The law computes what ``MX28Actuators.apply`` computes, bit for bit (``tests/test_actuator.py`` checks
both on the same inputs), for a quarter of the numpy law's cost per physics step (DART's own calls
included): on 26-vectors numpy's per-call overhead is the cost. The stepper makes a period's physics
steps (dartpy's getters, the law, the forces, ``world.step()``) from C, the calls the episode loop made
from Python, in the same order. Without Python.h the Python loop steps the compiled law; without a C
compiler, or where the build fails, the numpy law runs. Each fallback warns once: slower, the same
results.
"""

from __future__ import annotations

import ctypes
import os
import sysconfig
import tempfile
import warnings
from pathlib import Path

from symgait import ccompile

__all__ = ["ServoState", "servo_functions", "stepper_function"]

_SOURCE = Path(__file__).with_name("_servo.c")
_STEPPER = Path(__file__).with_name("_stepper.c")
_c_double, _c_long, _ptr = ctypes.c_double, ctypes.c_long, ctypes.c_void_p


class ServoState(ctypes.Structure):
    """``mx28_servo`` of ``_servo.c``: the buffers (numpy arrays' addresses) and constants of the law."""

    _fields_ = [("n", _c_long), ("goal", _ptr), ("omega", _ptr), ("stall", _ptr), ("gain", _ptr),
                ("coulomb", _ptr), ("half_play", _c_double), ("res", _c_double), ("inv_res", _c_double),
                ("inv_omega_s", _c_double), ("force", _ptr), ("duty", _ptr), ("q_log", _ptr),
                ("force_log", _ptr), ("duty_log", _ptr), ("damping", _ptr), ("no_load_speed", _c_double),
                ("scratch", _ptr), ("law_damping", _ptr), ("omega_log", _ptr), ("law_speed", _c_long),
                ("load_friction", _ptr), ("load_friction_low", _ptr), ("budget", _ptr),
                ("inv_stribeck_speed", _c_double), ("stribeck_exponent", _c_double), ("load_on", _c_long)]


_functions = None
_tried = False


def _build():
    """The library with the stepper (needs Python.h), else the law alone; raises CBuildError."""
    cache = ccompile.cache_root() / "kernels"
    include = sysconfig.get_paths()["include"]

    def compile_(sources, flags=()):
        nonlocal cache
        try:
            return ccompile.compile_shared_library(sources, cache=cache, extra_flags=flags)
        except ccompile.CacheNotWritable:   # a read-only home: the system's temporary directory
            cache = Path(tempfile.gettempdir()) / f"symgait-kernels-{os.getuid()}"
            return ccompile.compile_shared_library(sources, cache=cache, extra_flags=flags)
    try:
        return compile_([_SOURCE, _STEPPER], ("-std=c11", "-I", include)), None
    except ccompile.CompileFailed as exc:
        return compile_([_SOURCE]), exc


def _load():
    global _functions, _tried
    if _tried:
        return _functions
    _tried = True
    try:
        path, stepper_error = _build()
        # PyDLL: the GIL stays held, and an exception raised inside the stepper's calls propagates.
        library = ctypes.PyDLL(str(path))
        apply_row, period = library.mx28_apply_row, library.mx28_period
        run = None if stepper_error is not None else library.mx28_run
    except (ccompile.CBuildError, OSError, AttributeError) as exc:
        warnings.warn(f"symgait: the compiled servo law is unavailable ({exc}); the numpy law runs "
                      "instead (the same results, slower)", RuntimeWarning, stacklevel=3)
        return None
    if stepper_error is not None:
        first = str(stepper_error).strip().splitlines()[:2]
        warnings.warn(f"symgait: the compiled stepper is unavailable ({' '.join(first)}); the Python loop "
                      "steps the compiled law instead (the same results, slower)", RuntimeWarning, stacklevel=3)
    apply_row.restype = period.restype = None
    apply_row.argtypes = (ctypes.c_void_p, ctypes.c_long)
    period.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_double, ctypes.c_void_p)
    if run is not None:
        run.restype = ctypes.c_int
        run.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_long, *(ctypes.py_object,) * 7,
                        ctypes.c_void_p)
    _functions = apply_row, period, run
    return _functions


def servo_functions():
    """``(mx28_apply_row(state*, row), mx28_period(state*, steps, dt, out*))``, or None where they
    cannot be built (a warning says why, once per process)."""
    functions = _load()
    return None if functions is None else functions[:2]


def stepper_function():
    """``mx28_run(state*, row0, row1, positions, velocities, set_forces, force, step, pre, sample,
    mask*)`` of ``_stepper.c``, or None where it cannot be built (no compiler, or no Python.h)."""
    functions = _load()
    return None if functions is None else functions[2]

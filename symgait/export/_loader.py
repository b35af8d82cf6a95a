"""Load a generated controller back: a ``.py`` module by path, a ``.c`` file through ctypes.

C is compiled once to a shared library in a cache directory keyed by the sources, the compiler and
its flags (``$SYMGAIT_CACHE`` or ``~/.cache/symgait/controllers``); the build writes to a temporary
file and renames it, so concurrent loads of the same controller are safe.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from symgait.robot import N_JOINTS
from symgait.sim.observation import N_SENSORS

from ._errors import CompileError, CompilerNotFoundError, ExportError

__all__ = ["EXACT_FLAGS", "load_controller", "load_python_controller", "load_c_controller", "CController",
           "find_compiler", "compile_shared_library", "C_FLAGS", "cache_dir"]

# Flags that make the C compute exactly what the Python computes: no fused multiply-add, and no
# compile-time folding of libm calls with constant arguments (the compiler rounds those correctly,
# libm at run time - as Python calls it - may differ in the last bit).
EXACT_FLAGS = ("-ffp-contract=off", *(f"-fno-builtin-{f}" for f in ("sin", "cos", "tanh", "exp", "pow", "fmod")))
C_FLAGS = ("-std=c99", "-O2", *EXACT_FLAGS)
_COMPILERS = ("cc", "gcc", "clang")
_STEP_RE = re.compile(r"^unsigned\s+(\w+)_step\s*\(\s*(\w+)_state\s*\*", re.MULTILINE)


def find_compiler() -> list[str]:
    """The C compiler command: $CC if set, else the first of cc, gcc, clang on PATH."""
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise CompilerNotFoundError(f"$CC={env!r} is not an executable on PATH; set CC to a C99 "
                                        "compiler (e.g. CC=gcc) or unset it to use cc/gcc/clang")
        return command
    for name in _COMPILERS:
        path = shutil.which(name)
        if path:
            return [path]
    raise CompilerNotFoundError("no C compiler found (looked for $CC, cc, gcc, clang); install one "
                                "(e.g. apt-get install gcc) or set CC, or use the Python export (--lang python)")


def cache_dir() -> Path:
    root = os.environ.get("SYMGAIT_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "symgait"
    return base / "controllers"


def compile_shared_library(sources: list[Path], *, extra_flags: tuple[str, ...] = (),
                           cache: Path | None = None) -> Path:
    """Compile C sources (with headers beside them) to a cached shared library; return its path."""
    compiler = find_compiler()
    flags = [*C_FLAGS, *extra_flags, "-shared", "-fPIC"]
    digest = hashlib.sha256()
    digest.update("\0".join([*compiler, *flags]).encode())
    for source in sources:
        directory = source.parent
        digest.update(source.read_bytes())
        for header in sorted(directory.glob("*.h")):
            digest.update(header.name.encode() + header.read_bytes())
    out_dir = Path(cache) if cache is not None else cache_dir()
    library = out_dir / f"{sources[0].stem}-{digest.hexdigest()[:20]}.so"
    if library.is_file():
        return library
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(suffix=".so", dir=out_dir)
        os.close(fd)
    except OSError as exc:
        raise ExportError(f"cannot create the compile cache {out_dir}: {exc}; set SYMGAIT_CACHE to a "
                          "writable directory") from None
    command = [*compiler, *flags, "-o", tmp_name, *map(str, sources), "-lm"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as exc:
        os.unlink(tmp_name)
        raise CompileError(f"running {' '.join(command)} failed: {exc}") from None
    if result.returncode != 0:
        os.unlink(tmp_name)
        raise CompileError(f"compiling {', '.join(map(str, sources))} failed:\n{result.stderr.strip()}")
    os.replace(tmp_name, library)
    return library


def load_python_controller(path) -> object:
    """The ``Controller()`` of a generated Python module, imported by path (its step returns a list)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise ExportError(f"controller file {path} does not exist")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    stem = re.sub(r"\W", "_", path.stem)
    module_name = f"symgait_generated_{stem}_{digest}"
    module = sys.modules.get(module_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(module_name, path)
        if spec is None or spec.loader is None:
            raise ExportError(f"cannot import {path} as a Python module")
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - any failure of foreign code becomes one clear error
            raise ExportError(f"importing {path} failed: {type(exc).__name__}: {exc}") from None
        sys.modules[module_name] = module
    controller_class = getattr(module, "Controller", None)
    if controller_class is None:
        raise ExportError(f"{path} defines no Controller class; is it a module written by symgait export?")
    return controller_class()


class _State(ctypes.Structure):
    """The C ``<name>_state`` (templates/controller.h.j2); its size is checked against the library's."""

    _fields_ = [("t", ctypes.c_double), ("phase_l", ctypes.c_double), ("phase_r", ctypes.c_double),
                ("ramp", ctypes.c_double), ("status", ctypes.c_uint), ("status_since_reset", ctypes.c_uint)]


class CController:
    """A compiled C controller behind ctypes: ``reset()`` and ``step(t, obs) -> ndarray of 20``.

    ``status`` is what the last step returned and ``status_since_reset`` the OR of every step's since
    ``reset()``, as the C state keeps it (``<name>.h`` documents the flags).
    """

    def __init__(self, library: Path, prefix: str, source: Path | None = None):
        self.library_path = Path(library)
        self.prefix = prefix
        self.source = source
        lib = ctypes.CDLL(str(library))
        try:
            reset = getattr(lib, f"{prefix}_reset")
            step = getattr(lib, f"{prefix}_step")
            state_size = getattr(lib, f"{prefix}_state_size")
        except AttributeError as exc:
            raise ExportError(f"{library} lacks the controller functions of {prefix!r} ({exc}); "
                              "is it built from a file written by this version of symgait export? "
                              "(re-export it)") from None
        state_size.restype = ctypes.c_size_t
        state_size.argtypes = []
        if state_size() != ctypes.sizeof(_State):
            raise ExportError(f"{library}: the controller state has {state_size()} bytes, this symgait expects "
                              f"{ctypes.sizeof(_State)}; re-export the controller with this version")
        reset.restype = None
        reset.argtypes = [ctypes.c_void_p]
        step.restype = ctypes.c_uint
        step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p]
        self._lib = lib  # keeps the library loaded while the function pointers live
        self._reset, self._step = reset, step
        self._state = _State()
        self._state_ptr = ctypes.addressof(self._state)
        self._obs = np.zeros(N_SENSORS)
        self._out = np.zeros(N_JOINTS)
        self._obs_ptr = self._obs.ctypes.data
        self._out_ptr = self._out.ctypes.data
        self.status = 0
        self.reset()

    @property
    def status_since_reset(self) -> int:
        return int(self._state.status_since_reset)

    def reset(self) -> None:
        self._reset(self._state_ptr)
        self.status = 0

    def step(self, t, observation) -> np.ndarray:
        n = len(observation)
        if n == N_SENSORS:
            self._obs[:] = observation
        elif n > N_SENSORS:
            self._obs[:] = observation[:N_SENSORS]
        else:
            raise ValueError(f"observation has {n} values; the controller reads {N_SENSORS} "
                             "(symgait.sim.observation.SENSOR_NAMES)")
        self.status = int(self._step(self._state_ptr, t, self._obs_ptr, self._out_ptr))
        return self._out.copy()


def load_c_controller(path, *, cache: Path | None = None) -> CController:
    """Compile a generated ``<name>.c`` (its header beside it) and wrap it with ctypes."""
    path = Path(path).resolve()
    if not path.is_file():
        raise ExportError(f"controller file {path} does not exist")
    text = path.read_text(encoding="utf-8", errors="replace")
    match = _STEP_RE.search(text)
    if match is None or match.group(1) != match.group(2):
        raise ExportError(f"{path} has no 'unsigned <name>_step(<name>_state *...)' function; is it a "
                          "file written by this version of symgait export --lang c? (re-export it)")
    library = compile_shared_library([path], cache=cache)
    return CController(library, match.group(1), source=path)


def load_controller(path, *, cache: Path | None = None):
    """A controller object (``reset()``, ``step(t, observation)``) for a generated .py or .c file."""
    suffix = Path(path).suffix
    if suffix == ".py":
        return load_python_controller(path)
    if suffix == ".c":
        return load_c_controller(path, cache=cache)
    raise ExportError(f"cannot load {path}: expected a generated controller ending in .py or .c")

"""The system C compiler, and the cache of the shared libraries it builds.

Two users: generated C controllers (``symgait.export``) and the simulation's compiled servo law
(``symgait.sim._kernel``). A library is compiled once into a cache directory keyed by its sources,
the compiler and its flags (``$SYMGAIT_CACHE`` or ``~/.cache/symgait``, one subdirectory per user);
the build writes a temporary file and renames it, so concurrent builds of the same sources are safe.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

__all__ = ["EXACT_FLAGS", "C_FLAGS", "CBuildError", "CompilerNotFound", "CompileFailed", "CacheNotWritable", "find_compiler",
           "cache_root", "compile_shared_library"]

# Flags that make the C compute exactly what the Python computes: no fused multiply-add, and no
# compile-time folding of libm calls with constant arguments (the compiler rounds those correctly,
# libm at run time - as Python calls it - may differ in the last bit).
EXACT_FLAGS = ("-ffp-contract=off", *(f"-fno-builtin-{f}" for f in ("sin", "cos", "tanh", "exp", "pow", "fmod")))
C_FLAGS = ("-std=c99", "-O2", *EXACT_FLAGS)
_COMPILERS = ("cc", "gcc", "clang")


class CBuildError(ValueError):
    """A C build that could not run or failed; the message says why and the fix."""


class CompilerNotFound(CBuildError):
    """No C compiler on this machine (looked for $CC, cc, gcc, clang)."""


class CompileFailed(CBuildError):
    """The compiler rejected a file (the message holds its diagnostics) or could not run."""


class CacheNotWritable(CBuildError):
    """The cache directory cannot be created or written."""


def find_compiler() -> list[str]:
    """The C compiler command: $CC if set, else the first of cc, gcc, clang on PATH."""
    env = os.environ.get("CC", "").strip()
    if env:
        command = shlex.split(env)
        if shutil.which(command[0]) is None:
            raise CompilerNotFound(f"$CC={env!r} is not an executable on PATH; set CC to a C99 "
                                   "compiler (e.g. CC=gcc) or unset it to use cc/gcc/clang")
        return command
    for name in _COMPILERS:
        path = shutil.which(name)
        if path:
            return [path]
    raise CompilerNotFound("no C compiler found (looked for $CC, cc, gcc, clang); install one "
                           "(e.g. apt-get install gcc) or set CC")


def cache_root() -> Path:
    root = os.environ.get("SYMGAIT_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "symgait"


def compile_shared_library(sources: list[Path], *, cache: Path, extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile C sources (with headers beside them) to a shared library in ``cache``; return its path."""
    compiler = find_compiler()
    flags = [*C_FLAGS, *extra_flags, "-shared", "-fPIC"]
    digest = hashlib.sha256()
    digest.update("\0".join([*compiler, *flags]).encode())
    for source in sources:
        digest.update(source.read_bytes())
        for header in sorted(source.parent.glob("*.h")):
            digest.update(header.name.encode() + header.read_bytes())
    out_dir = Path(cache)
    library = out_dir / f"{sources[0].stem}-{digest.hexdigest()[:20]}.so"
    if library.is_file():
        return library
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(suffix=".so", dir=out_dir)
        os.close(fd)
    except OSError as exc:
        raise CacheNotWritable(f"cannot create the compile cache {out_dir}: {exc}; set SYMGAIT_CACHE to a "
                            "writable directory") from None
    command = [*compiler, *flags, "-o", tmp_name, *map(str, sources), "-lm"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as exc:
        os.unlink(tmp_name)
        raise CompileFailed(f"running {' '.join(command)} failed: {exc}") from None
    if result.returncode != 0:
        os.unlink(tmp_name)
        raise CompileFailed(f"compiling {', '.join(map(str, sources))} failed:\n{result.stderr.strip()}")
    os.replace(tmp_name, library)
    return library

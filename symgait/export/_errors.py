"""Errors of code generation and loading; all are ValueErrors whose message says the fix."""

from __future__ import annotations

__all__ = ["ExportError", "CompilerNotFoundError", "CompileError"]


class ExportError(ValueError):
    """A gait that cannot be exported, or a generated file that cannot be loaded."""


class CompilerNotFoundError(ExportError):
    """No C compiler on this machine (looked for $CC, cc, gcc, clang)."""


class CompileError(ExportError):
    """The C compiler rejected a file; the message holds its diagnostics."""

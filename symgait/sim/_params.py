"""What every model-parameter table of the simulation shares: numeric checks and sourced fields.

A table (``MX28Params``, ``SensorParams``) is a frozen dataclass whose fields each carry their
source in ``metadata["source"]``; ``sources`` lists them, ``check_numbers`` rejects what no
physical figure can be, with an error that names the field.
"""

from __future__ import annotations

import math
from dataclasses import fields

from symgait.quoting import quoted

__all__ = ["check_numbers", "sources"]


def check_numbers(table, *, positive=(), nonnegative=(), whole=(), flags=(), choices=None) -> None:
    """Every field finite; those named ``positive`` > 0, ``nonnegative`` >= 0, ``whole`` integral;
    those named ``flags`` true or false; those in ``choices`` (name -> allowed values) one of theirs."""
    kind = type(table).__name__
    choices = choices or {}
    for f in fields(table):
        value = getattr(table, f.name)
        if f.name in choices:
            if value not in choices[f.name]:
                raise ValueError(f"{kind}.{f.name} must be one of {', '.join(choices[f.name])}, got {quoted(value)}")
            continue
        if f.name in flags:
            if not isinstance(value, bool):
                raise ValueError(f"{kind}.{f.name} must be true or false, got {value!r}")
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{kind}.{f.name} must be a finite number, got {quoted(value)}")
    for name in positive:
        if getattr(table, name) <= 0:
            raise ValueError(f"{kind}.{name} must be > 0, got {getattr(table, name)}")
    for name in nonnegative:
        if getattr(table, name) < 0:
            raise ValueError(f"{kind}.{name} must be >= 0, got {getattr(table, name)}")
    for name in whole:
        if int(getattr(table, name)) != getattr(table, name):
            raise ValueError(f"{kind}.{name} must be a whole number, got {quoted(getattr(table, name))}")


def sources(cls) -> dict:
    """Field name -> where its figure comes from."""
    return {f.name: f.metadata["source"] for f in fields(cls)}

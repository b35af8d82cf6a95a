"""What both code printers share: the formula language check and table-driven operator printing.

The printers subclass SymPy's own Python and C99 printers so that sums and products come out in the
structure (term order, parenthesization, denominators) that ``sympy.lambdify`` gives the reference
controller: floating-point evaluation order is part of the semantics, and equal structure makes the
three implementations agree bit for bit. Every primitive with a format string in
``symgait.operators.OPERATORS`` prints from that string; anything outside the table is an error.
"""

from __future__ import annotations

import math

import sympy

from symgait.operators import OPERATORS, operator_of
from symgait.walking import INPUT_SYMBOLS

from ._errors import ExportError

__all__ = ["check_formula", "install_table_printers", "MAX_EXACT_INT", "MAX_POWER"]

MAX_EXACT_INT = 2 ** 53   # integers beyond this are not exact doubles; refuse rather than round
MAX_POWER = 64
_SYMBOL_NAMES = frozenset(s.name for s in INPUT_SYMBOLS)


def check_formula(expr: sympy.Basic, *, where: str = "formula") -> None:
    """Raise ExportError unless ``expr`` is built only from the operator table, inputs and numbers."""
    for node in sympy.preorder_traversal(expr):
        if node.is_Symbol:
            if node.name not in _SYMBOL_NAMES:
                raise ExportError(f"{where}: unknown input {node.name!r}; inputs are {', '.join(sorted(_SYMBOL_NAMES))}")
        elif node.is_Integer:
            if abs(int(node)) > MAX_EXACT_INT:
                raise ExportError(f"{where}: integer {node} is not exactly representable as a double")
        elif node.is_Rational:
            if abs(node.p) > MAX_EXACT_INT or node.q > MAX_EXACT_INT:
                raise ExportError(f"{where}: rational {node} has a numerator or denominator beyond 2**53")
        elif node.is_Float:
            if not math.isfinite(float(node)):
                raise ExportError(f"{where}: non-finite constant {node}")
        elif node.is_Number or node.is_NumberSymbol or node.is_Atom:
            raise ExportError(f"{where}: constant {node} is not a plain number; evaluate it first "
                              "(e.g. expr.evalf())")
        else:
            try:
                operator_of(node)
            except ValueError as exc:
                raise ExportError(f"{where}: {exc}") from None
            if node.is_Pow:
                exponent = node.exp
                if not (exponent.is_Integer and 0 < abs(int(exponent)) <= MAX_POWER):
                    raise ExportError(f"{where}: power {node} needs a nonzero integer exponent within "
                                      f"+/-{MAX_POWER}")


def _print_table_operator(self, expr):
    op = operator_of(expr)
    template = getattr(op, self.language)
    return template.format(*(self._print(arg) for arg in expr.args))


def _print_unknown_function(self, expr):
    raise ExportError(f"function {expr.func.__name__!r} is not in the operator table")


def install_table_printers(cls):
    """Class decorator: route every table primitive with a ``cls.language`` format to the table.

    SymPy's printers dispatch on ``_print_<ClassName>`` (e.g. ``_print_sin``) before falling back to
    ``_print_Function``, so one method per table head is installed.
    """
    for op in OPERATORS:
        if getattr(op, cls.language):
            setattr(cls, f"_print_{op.sympy_func.__name__}", _print_table_operator)
    cls._print_Function = _print_unknown_function
    return cls

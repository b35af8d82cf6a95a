"""The Python printer of formulas: SymPy's Python code printer, driven by the operator table.

Sums, products, quotients and integer powers print exactly as ``sympy.lambdify`` prints them for the
reference controller (same printer class, so the same evaluation order); primitives print from the
table's ``python`` format strings (``math.sin(x)``, ``_bell(x)``, ``_pdiv(a, b)``) and constants
print with ``repr``, which round-trips every double.
"""

from __future__ import annotations

import sympy
from sympy.printing.pycode import PythonCodePrinter

from ._errors import ExportError
from ._table import check_formula, install_table_printers

__all__ = ["PythonFormulaPrinter", "python_code"]


@install_table_printers
class PythonFormulaPrinter(PythonCodePrinter):
    """Prints one formula as a Python expression over the input symbols."""

    language = "python"
    printmethod = "_symgait_python"

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "inline": True, "strict": True})

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pow(self, expr, rational=False):
        if not expr.exp.is_Integer:
            raise ExportError(f"power {expr} needs an integer exponent")
        return super()._print_Pow(expr, rational=rational)


def python_code(expr: sympy.Expr, *, where: str = "formula") -> str:
    """The Python expression for a formula (checked against the operator table first)."""
    check_formula(expr, where=where)
    return PythonFormulaPrinter().doprint(expr)

"""The C99 printer of formulas: SymPy's C99 code printer, driven by the operator table.

The generated C must compute what the reference (``sympy.lambdify`` with Python floats) computes, in
the same order and with the same libm calls, and must turn every operation that raises in Python into
NaN (the formula then fails, as in Python, because NaN propagates through all operators):

* products print in the structure of SymPy's Python printer (numerator factors, then one division by
  the denominator), the division as ``symgait_div(n, d)``: ``n / d``, NaN where ``d == 0`` (Python's
  ZeroDivisionError);
* integer powers print as ``symgait_pow(x, n)``: libm ``pow`` exactly as CPython's ``float ** int`` calls
  it, NaN where CPython raises (a finite base overflowing, zero to a negative power);
* ``x**-1`` prints as ``symgait_div(1.0, x)``, as the Python printer writes it ``1/x``;
* sin, cos, tanh, bell and pdiv print from the table's ``c`` format strings; C's sin/cos already give
  NaN for an infinite argument (Python raises ValueError);
* numbers print as exact double literals (``repr``); a rational prints as the double Python's true
  division of its integers gives.
"""

from __future__ import annotations

import sympy
from sympy.core.mul import _keep_coeff
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE, precedence

from ._errors import ExportError
from ._table import check_formula, install_table_printers

__all__ = ["CFormulaPrinter", "c_code", "C_HELPERS"]

# Helpers the printed formulas call (besides the table's symgait_bell / symgait_pdiv).
C_HELPERS = ("symgait_div", "symgait_pow")


@install_table_printers
class CFormulaPrinter(C99CodePrinter):
    """Prints one formula as a C99 expression over the input symbols (doubles)."""

    language = "c"
    printmethod = "_symgait_c"

    def __init__(self):
        super().__init__({"strict": True})

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"

    def _print_Rational(self, expr):
        return repr(int(expr.p) / int(expr.q))

    def _print_Pow(self, expr):
        if not expr.exp.is_Integer:
            raise ExportError(f"power {expr} needs an integer exponent")
        n = int(expr.exp)
        if n == -1:
            return f"symgait_div(1.0, {self._print(expr.base)})"
        return f"symgait_pow({self._print(expr.base)}, {n})"

    def _print_Mul(self, expr):
        # sympy.printing.codeprinter.CodePrinter._print_Mul (which the Python printer uses), with the
        # final division printed as symgait_div(numerator, denominator).
        prec = precedence(expr)
        c, e = expr.as_coeff_Mul()
        if c < 0:
            expr = _keep_coeff(-c, e)
            sign = "-"
        else:
            sign = ""
        a, b, pow_paren = [], [], []
        if self.order not in ("old", "none"):
            args = expr.as_ordered_factors()
        else:
            args = sympy.Mul.make_args(expr)
        for item in args:
            if item.is_commutative and item.is_Pow and item.exp.is_Rational and item.exp.is_negative:
                if item.exp != -1:
                    b.append(sympy.Pow(item.base, -item.exp, evaluate=False))
                else:
                    if len(item.args[0].args) != 1 and isinstance(item.base, sympy.Mul):
                        pow_paren.append(item)
                    b.append(sympy.Pow(item.base, -item.exp))
            else:
                a.append(item)
        a = a or [sympy.S.One]
        if len(a) == 1 and sign == "-":
            a_str = [self.parenthesize(a[0], 0.5 * (PRECEDENCE["Pow"] + PRECEDENCE["Mul"]))]
        else:
            a_str = [self.parenthesize(x, prec) for x in a]
        b_str = [self.parenthesize(x, prec) for x in b]
        for item in pow_paren:
            if item.base in b:
                b_str[b.index(item.base)] = "(%s)" % b_str[b.index(item.base)]
        numerator = "*".join(a_str)
        if not b:
            return sign + numerator
        # The sign stays outside, as in Python's "-a/b", so sums print "x - ..." in both languages
        # ((-a)/b and -(a/b) are the same double).
        return f"{sign}symgait_div({numerator}, {'*'.join(b_str)})"


def c_code(expr: sympy.Expr, *, where: str = "formula") -> str:
    """The C99 expression for a formula (checked against the operator table first)."""
    check_formula(expr, where=where)
    return CFormulaPrinter().doprint(expr)

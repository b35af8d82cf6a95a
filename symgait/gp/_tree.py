"""Addressing, measuring and checking the canonical SymPy trees that GP individuals are.

GP operates on the tree SymPy itself keeps (``expr.args``), after its automatic canonicalisation:
``Add`` and ``Mul`` are n-ary, ``a - b`` is ``Add(a, Mul(-1, b))``, ``x*x`` is ``Pow(x, 2)``. So

* a node's address is its preorder path of argument indices (``()`` is the root);
* size is the node count of that tree (the -1 of a negation and a power's exponent count);
* depth is the longest root-to-leaf edge count (a leaf has depth 0);
* a power's exponent is not a variation point (it must stay a small integer), its base is.

Replacing a subtree rebuilds the path to the root with ``node.func(*args)``, so the result is
canonical again and limits are checked on what is actually kept, never on an intermediate tree.
"""

from __future__ import annotations

import math

import sympy

from symgait.operators import operator_of

__all__ = ["round_floats", "tree_size", "tree_depth", "variation_points", "subtree_at", "replace_at",
           "check_expr", "MAX_EXPONENT"]

MAX_EXPONENT = 16  # as symgait.serialize accepts
_MAX_MAGNITUDE = 1e100  # constants beyond this are numerically meaningless in a controller


def round_floats(expr: sympy.Basic, digits: int) -> sympy.Basic:
    """``expr`` with every float rounded to ``digits`` significant digits (SymPy folds constants,
    e.g. ``sin(0.3)``, to full precision; rounding keeps genomes readable and their keys few)."""
    floats = expr.atoms(sympy.Float)
    mapping = {}
    for f in floats:
        value = float(f)
        if value != 0 and math.isfinite(value):
            rounded = float(f"{value:.{digits - 1}e}")
            if rounded != value:
                mapping[f] = sympy.Float(rounded)
    return expr.xreplace(mapping) if mapping else expr


def tree_size(expr: sympy.Basic) -> int:
    return 1 + sum(tree_size(a) for a in expr.args)


def tree_depth(expr: sympy.Basic) -> int:
    return 1 + max(tree_depth(a) for a in expr.args) if expr.args else 0


def variation_points(expr: sympy.Basic) -> tuple[list[tuple[int, ...]], list[tuple[int, ...]]]:
    """(internal node paths, leaf paths) in preorder, excluding power exponents."""
    internal: list[tuple[int, ...]] = []
    leaves: list[tuple[int, ...]] = []

    def walk(node, path):
        if not node.args:
            leaves.append(path)
            return
        internal.append(path)
        args = node.args[:1] if node.is_Pow else node.args
        for i, a in enumerate(args):
            walk(a, path + (i,))

    walk(expr, ())
    return internal, leaves


def subtree_at(expr: sympy.Basic, path: tuple[int, ...]) -> sympy.Basic:
    for i in path:
        expr = expr.args[i]
    return expr


def replace_at(expr: sympy.Basic, path: tuple[int, ...], new: sympy.Basic) -> sympy.Basic:
    """``expr`` with the node at ``path`` replaced by ``new``, re-canonicalised by SymPy."""
    if not path:
        return new
    args = list(expr.args)
    args[path[0]] = replace_at(args[path[0]], path[1:], new)
    return expr.func(*args)


def check_expr(expr: sympy.Basic, terminals, max_size: int, max_depth: int) -> str | None:
    """Why ``expr`` is not a valid slot expression, or None if it is.

    Valid: every head is in the operator table, numbers are finite integers or floats of moderate
    magnitude, powers have integer exponents within +/-MAX_EXPONENT, symbols are in ``terminals``,
    and the size and depth limits hold. (Exactly what ``symgait.serialize`` can round-trip.)
    """
    count = 0

    def walk(node, level) -> str | None:
        nonlocal count
        count += 1
        if count > max_size:
            return f"more than {max_size} nodes"
        if level > max_depth:
            return f"deeper than {max_depth}"
        if node.is_Symbol:
            return None if node.name in terminals else f"symbol {node.name!r} is not a terminal"
        if node.is_Number:
            if node.is_Integer:
                return None if abs(int(node)) <= _MAX_MAGNITUDE else f"integer {node} too large"
            if node.is_Float:
                value = float(node)
                return None if math.isfinite(value) and abs(value) <= _MAX_MAGNITUDE else f"number {node} out of range"
            return f"number {node} is neither an integer nor a float"
        if not node.args:
            return f"leaf {node!r} is not a symbol or number"
        try:
            operator_of(node)
        except ValueError as exc:
            return str(exc)
        if node.is_Pow:
            e = node.args[1]
            if not (e.is_Integer and abs(int(e)) <= MAX_EXPONENT):
                return f"power {node} needs an integer exponent within +/-{MAX_EXPONENT}"
        for a in node.args:
            why = walk(a, level + 1)
            if why:
                return why
        return None

    return walk(expr, 0)

"""Random expressions: constants, terminals, grown and full trees, ramped half-and-half.

Trees are built from the primitive set's GP functions (``op.build``) and SymPy canonicalises them
as they are built; the construction depth is the GP depth, the limits of ``GPConfig`` are checked
on the canonical result (``check_expr``), and a tree that breaks them is drawn again.
"""

from __future__ import annotations

import numpy as np
import sympy

from symgait.gp._config import GPConfig, PrimitiveSet
from symgait.gp._genome import Genome
from symgait.gp._tree import check_expr, round_floats
from symgait.operators import OPERATOR_BY_NAME

__all__ = ["round_significant", "Primitives", "ramped_half_and_half"]

_GROW_TERMINAL_PROBABILITY = 0.3


def round_significant(value: float, digits: int) -> float:
    """``value`` rounded to ``digits`` significant digits."""
    if value == 0 or not np.isfinite(value):
        return float(value)
    return float(f"{value:.{digits - 1}e}")


class Primitives:
    """A PrimitiveSet ready for drawing: operators, cumulative weights and symbol objects."""

    def __init__(self, pset: PrimitiveSet):
        self.pset = pset
        self.terminals = frozenset(pset.terminals)
        self.ops = [OPERATOR_BY_NAME[name] for name, w in pset.functions if w > 0]
        weights = np.array([w for _, w in pset.functions if w > 0])
        self._cum = np.cumsum(weights / weights.sum())
        # Same assumptions as symgait.gait.INPUT_SYMBOLS, so symbols compare equal across modules.
        self.variables = [sympy.Symbol(n, real=True) for n in pset.variables]
        self.feedback = [sympy.Symbol(n, real=True) for n in pset.feedback_variables] if pset.feedback else []

    def constant(self, rng: np.random.Generator) -> sympy.Float:
        lo, hi = self.pset.erc_range
        return sympy.Float(round_significant(rng.uniform(lo, hi), self.pset.erc_digits))

    def terminal(self, rng: np.random.Generator) -> sympy.Basic:
        if rng.random() < self.pset.erc_probability or not (self.variables or self.feedback):
            return self.constant(rng)
        if self.feedback and (not self.variables or rng.random() < self.pset.feedback_probability):
            return self.feedback[int(rng.integers(len(self.feedback)))]
        return self.variables[int(rng.integers(len(self.variables)))]

    def operator(self, rng: np.random.Generator, arity: int | None = None):
        """A weighted random GP function; with ``arity``, one that can take that many arguments."""
        if arity is None:
            return self.ops[min(int(np.searchsorted(self._cum, rng.random(), side="right")), len(self.ops) - 1)]
        fits = [i for i, op in enumerate(self.ops) if op.arity == arity or (op.arity is None and arity >= 2)]
        if not fits:
            return None
        w = np.diff(np.concatenate([[0.0], self._cum]))[fits]
        return self.ops[fits[min(int(np.searchsorted(np.cumsum(w / w.sum()), rng.random(), side="right")),
                                 len(fits) - 1)]]

    def tree(self, rng: np.random.Generator, depth: int, method: str) -> sympy.Basic:
        """A 'full' or 'grow' tree of GP depth <= ``depth`` (a function at the root if depth > 0)."""

        def build(level):
            if level >= depth or (method == "grow" and level > 0 and rng.random() < _GROW_TERMINAL_PROBABILITY):
                return self.terminal(rng)
            op = self.operator(rng)
            return op.build(*(build(level + 1) for _ in range(op.arity or 2)))

        return build(0)

    def valid_tree(self, rng, depth: int, method: str, config: GPConfig) -> sympy.Basic:
        """A tree whose canonical form obeys the limits; a terminal after ``max_retries`` misses."""
        for _ in range(config.max_retries):
            expr = round_floats(self.tree(rng, depth, method), self.pset.erc_digits)
            if check_expr(expr, self.terminals, config.max_size, config.max_depth) is None:
                return expr
        return self.terminal(rng)


def ramped_half_and_half(rng: np.random.Generator, prims: Primitives, config: GPConfig, count: int,
                         *, avoid: set[str] | None = None) -> list[Genome]:
    """``count`` genomes, depths ramped over ``config.init_depth``, half full and half grown.

    Duplicates (and keys in ``avoid``) are redrawn a few times so the first generation is diverse.
    """
    lo, hi = config.init_depth
    depths = list(range(lo, hi + 1))
    seen = set(avoid or ())
    out: list[Genome] = []
    for i in range(count):
        depth = depths[i % len(depths)]
        method = "full" if (i // len(depths)) % 2 == 0 else "grow"
        for _ in range(config.max_retries):
            genome = Genome(config.slots, tuple(prims.valid_tree(rng, depth, method, config)
                                                for _ in config.slots))
            if genome.key not in seen:
                break
        seen.add(genome.key)
        out.append(genome)
    return out

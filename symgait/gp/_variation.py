"""Variation operators on genomes of canonical SymPy trees.

Every operator returns genomes whose every slot passes ``check_expr`` (operator table, terminals,
size and depth limits): an attempt that breaks them is redrawn up to ``config.max_retries`` times,
then the parent is returned unchanged. Points are drawn with Koza's bias: a function node with
probability ``config.internal_node_bias`` when the tree has one, else a leaf.

* subtree_crossover: swap random subtrees of the same slot of two parents (two children);
* slot_swap: swap whole slot expressions between two parents (uniform over slots, two children);
* subtree_mutation: replace a random subtree with a grown tree of depth <= ``mutation_depth``;
* insertion: a random subtree x becomes ``op(x, t)`` or ``op(t, x)``, with op a two-argument function
  (add, sub, mul, pdiv by their weights) and t a grown tree of depth < ``mutation_depth``: a formula
  grows by a term (a CPG is a sum of primitives) or a factor, and keeps what it had;
* reflex: a slot's formula f becomes ``f + c*s``, a new linear feedback pathway from a random sensory
  input s with an ERC gain c (with feedback only; without, the parent is returned);
* point_mutation: a leaf becomes another terminal, a function node another function of its arity;
* constant_perturbation: one constant c becomes c + N(0, sigma * max(|c|, 0.1)), re-rounded;
* shrink: a function node is replaced by one of its arguments;
* hoist: a proper subtree becomes the whole slot expression;
* reproduction: a copy.
"""

from __future__ import annotations

import numpy as np
import sympy

from symgait.gp._config import GPConfig
from symgait.gp._generate import Primitives, round_significant
from symgait.gp._genome import Genome
from symgait.gp._tree import check_expr, replace_at, round_floats, subtree_at, variation_points

__all__ = ["Variation", "CROSSOVERS"]

CROSSOVERS = frozenset({"subtree_crossover", "slot_swap"})


class Variation:
    """The variation operators of one configuration; all randomness comes from the caller's rng."""

    def __init__(self, prims: Primitives, config: GPConfig):
        self.prims = prims
        self.config = config

    def apply(self, name: str, rng: np.random.Generator, parents: list[Genome]) -> list[Genome]:
        """Children of ``parents`` (two for crossovers, else one) by the named operator."""
        if name in CROSSOVERS:
            return getattr(self, name)(rng, parents[0], parents[1])
        if name == "reproduction":
            return [parents[0]]
        return [self._mutate(rng, parents[0], getattr(self, "_" + name))]

    # -- helpers ---------------------------------------------------------------------------------

    def valid(self, expr: sympy.Basic) -> bool:
        c = self.config
        return check_expr(expr, self.prims.terminals, c.max_size, c.max_depth) is None

    def finish(self, expr: sympy.Basic) -> sympy.Basic:
        """Folded constants rounded like ERCs (the canonical form every child is kept in)."""
        return round_floats(expr, self.prims.pset.erc_digits)

    def _point(self, rng, expr, *, proper: bool = False):
        internal, leaves = variation_points(expr)
        if proper:
            internal = [p for p in internal if p]
            leaves = [p for p in leaves if p]
        if internal and (not leaves or rng.random() < self.config.internal_node_bias):
            return internal[int(rng.integers(len(internal)))]
        if leaves:
            return leaves[int(rng.integers(len(leaves)))]
        return None

    def _mutate(self, rng, parent: Genome, op) -> Genome:
        index = int(rng.integers(len(parent.exprs)))
        expr = parent.exprs[index]
        for _ in range(self.config.max_retries):
            new = op(rng, expr)
            if new is None:
                break
            new = self.finish(new)
            if self.valid(new):
                return parent.replace(index, new)
        return parent

    # -- crossovers ------------------------------------------------------------------------------

    def subtree_crossover(self, rng, a: Genome, b: Genome) -> list[Genome]:
        index = int(rng.integers(len(a.exprs)))
        ea, eb = a.exprs[index], b.exprs[index]
        children: list[Genome | None] = [None, None]
        for _ in range(self.config.max_retries):
            pa, pb = self._point(rng, ea), self._point(rng, eb)
            sa, sb = subtree_at(ea, pa), subtree_at(eb, pb)
            if children[0] is None:
                new = self.finish(replace_at(ea, pa, sb))
                if self.valid(new):
                    children[0] = a.replace(index, new)
            if children[1] is None:
                new = self.finish(replace_at(eb, pb, sa))
                if self.valid(new):
                    children[1] = b.replace(index, new)
            if children[0] is not None and children[1] is not None:
                break
        return [children[0] or a, children[1] or b]

    def slot_swap(self, rng, a: Genome, b: Genome) -> list[Genome]:
        n = len(a.exprs)
        if n < 2:
            return [a, b]
        mask = rng.random(n) < 0.5
        if mask.all() or not mask.any():  # swapping all or none would just copy the parents
            mask[int(rng.integers(n))] ^= True
        ca = tuple(eb if m else ea for ea, eb, m in zip(a.exprs, b.exprs, mask))
        cb = tuple(ea if m else eb for ea, eb, m in zip(a.exprs, b.exprs, mask))
        return [Genome(a.slots, ca), Genome(a.slots, cb)]

    # -- mutations (expr -> new expr, or None when the operator does not apply) -----------------

    def _subtree_mutation(self, rng, expr):
        path = self._point(rng, expr)
        depth = int(rng.integers(self.config.mutation_depth + 1))
        return replace_at(expr, path, self.prims.tree(rng, depth, "grow"))

    def _insertion(self, rng, expr):
        path = self._point(rng, expr)
        op = self.prims.operator(rng, arity=2)
        if op is None:
            return None
        x = subtree_at(expr, path)
        term = self.prims.tree(rng, int(rng.integers(max(1, self.config.mutation_depth))), "grow")
        return replace_at(expr, path, op.build(x, term) if rng.random() < 0.5 else op.build(term, x))

    def _reflex(self, rng, expr):
        if not self.prims.feedback:
            return None
        sensor = self.prims.feedback[int(rng.integers(len(self.prims.feedback)))]
        return expr + self.prims.constant(rng) * sensor

    def _point_mutation(self, rng, expr):
        path = self._point(rng, expr)
        node = subtree_at(expr, path)
        for _ in range(self.config.max_retries):
            if node.args:
                op = self.prims.operator(rng, arity=len(node.args))
                if op is None:
                    return None
                new = op.build(*node.args)
            else:
                new = self.prims.terminal(rng)
            if new != node:
                return replace_at(expr, path, new)
        return None

    def _constant_perturbation(self, rng, expr):
        _, leaves = variation_points(expr)
        constants = [p for p in leaves if subtree_at(expr, p).is_Number]
        if not constants:
            return self._point_mutation(rng, expr)
        path = constants[int(rng.integers(len(constants)))]
        c = float(subtree_at(expr, path))
        value = c + rng.normal(0.0, self.config.constant_sigma * max(abs(c), 0.1))
        return replace_at(expr, path, sympy.Float(round_significant(value, self.prims.pset.erc_digits)))

    def _shrink(self, rng, expr):
        internal, _ = variation_points(expr)
        if not internal:
            return None
        path = internal[int(rng.integers(len(internal)))]
        node = subtree_at(expr, path)
        args = node.args[:1] if node.is_Pow else node.args
        return replace_at(expr, path, args[int(rng.integers(len(args)))])

    def _hoist(self, rng, expr):
        path = self._point(rng, expr, proper=True)
        return None if path is None else subtree_at(expr, path)

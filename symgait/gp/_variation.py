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
* constant_perturbation: one constant c becomes c + N(0, sigma * max(|c|, 0.1));
* shrink: a function node is replaced by one of its arguments;
* hoist: a proper subtree becomes the whole slot expression;
* reproduction: a copy.

A child differs from its parent only where the operator touched it (and where SymPy folds what it
touched with its neighbours, e.g. 0.3*(2*x) is 0.6*x): constants keep full precision. With
``config.round_offspring`` (the engine before 15 December 2026, kept so old runs resume bit for bit)
every float of a touched slot is rounded to ``erc_digits`` significant digits.

In the motion grammar (``_grammar.py``) the points carry the type of their position, and every
operator keeps the types: a crossover point of the other parent, a new subtree, a point-mutated
function or terminal, an inserted term, a shrunk node's argument and a hoisted subtree all fit the
position they go to, and the child must be a sentence (``Primitives.check``). Untyped, every point
is a "value" that anything fits, and the draws are exactly those of the engine before the grammar.
"""

from __future__ import annotations

import numpy as np
import sympy

from symgait.gp._config import GPConfig
from symgait.gp._generate import Primitives, round_significant
from symgait.gp._genome import Genome
from symgait.gp._grammar import HARMONIC, PHASE_ARG, SIGNAL, VALUE
from symgait.gp._tree import replace_at, round_floats, subtree_at, variation_points

__all__ = ["Variation", "CROSSOVERS"]

CROSSOVERS = frozenset({"subtree_crossover", "slot_swap"})
_AGAIN = object()  # a mutation's draw that missed its purpose: draw again (None: the operator does not apply)


def _keeps(old: sympy.Basic, new: sympy.Basic) -> bool:
    """Whether ``new`` still holds every symbol of ``old`` and every constant (or its negation)."""
    if not old.free_symbols <= new.free_symbols:
        return False
    kept = {float(f) for f in new.atoms(sympy.Float)}
    return all(float(f) in kept or -float(f) in kept for f in old.atoms(sympy.Float))


class Variation:
    """The variation operators of one configuration; all randomness comes from the caller's rng."""

    def __init__(self, prims: Primitives, config: GPConfig):
        self.prims = prims
        self.config = config
        self.grammar = prims.grammar

    def apply(self, name: str, rng: np.random.Generator, parents: list[Genome]) -> list[Genome]:
        """Children of ``parents`` (two for crossovers, else one) by the named operator."""
        if name in CROSSOVERS:
            return getattr(self, name)(rng, parents[0], parents[1])
        if name == "reproduction":
            return [parents[0]]
        return [self._mutate(rng, parents[0], getattr(self, "_" + name))]

    # -- helpers ---------------------------------------------------------------------------------

    def valid(self, expr: sympy.Basic) -> bool:
        return self.prims.check(expr, self.config) is None

    def finish(self, expr: sympy.Basic) -> sympy.Basic:
        """The child as kept: unchanged, or (``round_offspring``, old runs) with rounded floats."""
        return round_floats(expr, self.prims.pset.erc_digits) if self.config.round_offspring else expr

    def fits(self, expr: sympy.Basic, kind: str) -> bool:
        """Whether ``expr`` may stand at a position of type ``kind`` (always, untyped)."""
        return self.grammar is None or self.grammar.fits(expr, kind)

    def points(self, expr) -> tuple[list, list]:
        """(internal, leaves) as (path, position type) in preorder (see ``Grammar.points``)."""
        if self.grammar is not None:
            return self.grammar.points(expr)
        internal, leaves = variation_points(expr)
        return [(p, VALUE) for p in internal], [(p, VALUE) for p in leaves]

    def _choose(self, rng, internal, leaves):
        """Koza's bias: a function node with probability internal_node_bias when there is one."""
        if internal and (not leaves or rng.random() < self.config.internal_node_bias):
            return internal[int(rng.integers(len(internal)))]
        if leaves:
            return leaves[int(rng.integers(len(leaves)))]
        return None

    def _point(self, rng, expr, *, proper: bool = False, where=None):
        """A (path, type) point; ``where(path, type)`` filters the candidates; None if there is none."""
        internal, leaves = self.points(expr)
        if proper:
            internal = [p for p in internal if p[0]]
            leaves = [p for p in leaves if p[0]]
        if where is not None:
            internal = [p for p in internal if where(*p)]
            leaves = [p for p in leaves if where(*p)]
        return self._choose(rng, internal, leaves)

    def _mutate(self, rng, parent: Genome, op) -> Genome:
        index = int(rng.integers(len(parent.exprs)))
        expr = parent.exprs[index]
        for _ in range(self.config.max_retries):
            new = op(rng, expr)
            if new is None:
                break
            if new is _AGAIN:
                continue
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
            pa, ka = self._point(rng, ea)
            sa = subtree_at(ea, pa)
            # The other parent's point holds a subtree that fits this position's type.
            other = self._point(rng, eb, where=lambda path, kind: self.fits(subtree_at(eb, path), ka))
            if other is None:
                continue
            pb, kb = other
            sb = subtree_at(eb, pb)
            if children[0] is None:
                new = self.finish(replace_at(ea, pa, sb))
                if self.valid(new):
                    children[0] = a.replace(index, new)
            if children[1] is None and self.fits(sa, kb):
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
        path, kind = self._point(rng, expr)
        depth = int(rng.integers(self.config.mutation_depth + 1))
        return replace_at(expr, path, self.prims.tree(rng, depth, "grow", kind))

    def _insertion(self, rng, expr):
        # A term or factor joins a value. Not a signal (a phase shift or divisor): without feedback a
        # signal is a constant, and a constant joined to it would fold into a new constant.
        point = self._point(rng, expr, where=lambda path, kind: kind == VALUE)
        if point is None:
            return None
        path, _ = point
        op = self.prims.operator(rng, arity=2)
        if op is None:
            return None
        x = subtree_at(expr, path)
        # A term that fits every argument of op, so both orders are open (pdiv's divisor is a signal).
        term_kind = SIGNAL if self.grammar is not None and SIGNAL in op.arg_types else VALUE
        term = self.prims.tree(rng, int(rng.integers(max(1, self.config.mutation_depth))), "grow", term_kind)
        built = op.build(x, term) if rng.random() < 0.5 else op.build(term, x)
        if not self.config.round_offspring and not (built.has(x) or built.has(-x)):
            return _AGAIN  # x - x, or a constant folded into x's: it lost what it had
        child = replace_at(expr, path, built)
        if not self.config.round_offspring and not _keeps(expr, child):
            return _AGAIN  # folded with x's neighbours: phi + (c - phi) is c, and sin(c) a number
        return child

    def _reflex(self, rng, expr):
        if not self.prims.feedback:
            return None
        sensor = self.prims.feedback[int(rng.integers(len(self.prims.feedback)))]
        return expr + self.prims.constant(rng) * sensor

    def _point_mutation(self, rng, expr):
        path, kind = self._point(rng, expr)
        node = subtree_at(expr, path)
        if kind == PHASE_ARG and node.is_Add:  # k*phi + c: the point is its harmonic (c is a point of its own)
            i = next(i for i, a in enumerate(node.args) if a.has(self.grammar.phase))
            path, kind, node = path + (i,), HARMONIC, node.args[i]
        for _ in range(self.config.max_retries):
            if kind in (PHASE_ARG, HARMONIC):
                new = self.prims.harmonic(rng)  # another harmonic of the phase
            elif node.args:
                op = self.prims.operator(rng, arity=len(node.args), args=node.args)
                if op is None:
                    return None
                new = op.build(*node.args)
            else:
                new = self.prims.terminal(rng, kind)
            if new != node:
                return replace_at(expr, path, new)
        return None

    def _constant_perturbation(self, rng, expr):
        _, leaves = self.points(expr)
        constants = [p for p, kind in leaves if kind in (VALUE, SIGNAL) and subtree_at(expr, p).is_Number]
        if not constants:
            return self._point_mutation(rng, expr)
        path = constants[int(rng.integers(len(constants)))]
        c = float(subtree_at(expr, path))
        value = c + rng.normal(0.0, self.config.constant_sigma * max(abs(c), 0.1))
        if self.config.round_offspring:
            value = round_significant(value, self.prims.pset.erc_digits)
        return replace_at(expr, path, sympy.Float(value))

    def _shrink(self, rng, expr):
        # A node becomes one of its arguments that fits the node's position (sin(phi + c) has none).
        internal, _ = self.points(expr)
        choices = []
        for path, kind in internal:
            node = subtree_at(expr, path)
            args = node.args[:1] if node.is_Pow else node.args
            fitting = [a for a in args if self.fits(a, kind)]
            if fitting:
                choices.append((path, fitting))
        if not choices:
            return None
        path, fitting = choices[int(rng.integers(len(choices)))]
        return replace_at(expr, path, fitting[int(rng.integers(len(fitting)))])

    def _hoist(self, rng, expr):
        point = self._point(rng, expr, proper=True, where=lambda path, kind: self.fits(subtree_at(expr, path), VALUE))
        return None if point is None else subtree_at(expr, point[0])

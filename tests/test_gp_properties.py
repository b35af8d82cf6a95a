"""Property tests of the GP's trees, variation operators, serialization and protected operators."""

import json
import math
from collections import Counter

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from symgait.gp import (GAIT_SLOTS, VARIATION_OPERATORS, Genome, GPConfig, Primitives, PrimitiveSet, Variation,
                        check_expr, population_from_dict, population_to_dict, ramped_half_and_half,
                        replace_at, subtree_at, tree_depth, tree_size)
from symgait.operators import LAMBDIFY_MODULES, OPERATOR_BY_NAME, bell, operator_of, pdiv, py_bell, py_pdiv
from symgait.serialize import FormatError, text_to_expr
from symgait.walking import FEEDBACK_INPUTS, INPUT_SYMBOLS, PHASE

GAIT = {"phase": PHASE, "inputs": FEEDBACK_INPUTS}  # the walking task's terminal names (PrimitiveSet.gait)

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

configs = st.builds(
    lambda feedback, max_depth, max_size, erc, grammar, rounding: GPConfig(
        primitives=PrimitiveSet.gait(**GAIT, feedback=feedback, erc_probability=erc, grammar=grammar),
        # (a primitive is a leaf of the construction but 4-6 nodes: the grammar's trees start shallower)
        population_size=8, max_depth=max_depth, max_size=max_size,
        init_depth=(1, min(3 if grammar == "none" else 2, max_depth)), mutation_depth=3, round_offspring=rounding),
    feedback=st.booleans(), max_depth=st.integers(2, 8), max_size=st.integers(4, 40),
    erc=st.sampled_from([0.0, 0.3, 0.8]), grammar=st.sampled_from(["stride", "motion", "none"]), rounding=st.booleans(),
)


def _population(config, seed, count=6):
    rng = np.random.default_rng(seed)
    prims = Primitives(config.primitives)
    return rng, prims, ramped_half_and_half(rng, prims, config, count)


def _assert_valid(genome, config, prims):
    assert genome.slots == config.slots
    for expr in genome.exprs:
        assert check_expr(expr, prims.terminals, config.max_size, config.max_depth) is None
        assert prims.check(expr, config) is None  # in the motion grammar: a sentence
        assert tree_size(expr) <= config.max_size
        assert tree_depth(expr) <= config.max_depth


@SETTINGS
@given(config=configs, seed=st.integers(0, 2**32 - 1))
def test_every_variation_returns_valid_genomes_within_limits(config, seed):
    rng, prims, pop = _population(config, seed)
    variation = Variation(prims, config)
    for genome in pop:
        _assert_valid(genome, config, prims)
    for _ in range(3):  # a few rounds, so operators also see their own offspring
        children = []
        for name in VARIATION_OPERATORS:
            parents = [pop[int(rng.integers(len(pop)))], pop[int(rng.integers(len(pop)))]]
            out = variation.apply(name, rng, parents)
            assert len(out) == (2 if name in ("subtree_crossover", "slot_swap") else 1)
            for child in out:
                _assert_valid(child, config, prims)
            children.extend(out)
        pop = children


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), max_depth=st.integers(2, 8), grammar=st.sampled_from(["stride", "motion", "none"]))
def test_feedback_off_never_yields_sensory_symbols(seed, max_depth, grammar):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=False, erc_probability=0.1, grammar=grammar),
                      population_size=8, max_depth=max_depth,
                      init_depth=(1, min(4 if grammar == "none" else 2, max_depth)))
    rng, prims, pop = _population(config, seed, count=10)
    variation = Variation(prims, config)
    sensory = {sympy.Symbol(n, real=True) for n in FEEDBACK_INPUTS}
    for _ in range(4):
        pop = [c for name in VARIATION_OPERATORS for c in variation.apply(name, rng, [pop[0], pop[-1]])] + pop
        pop = pop[:12]
        for genome in pop:
            for expr in genome.exprs:
                assert not (expr.free_symbols & sensory)


@SETTINGS
@given(config=configs, seed=st.integers(0, 2**32 - 1))
def test_serialization_round_trips_exactly(config, seed):
    rng, prims, pop = _population(config, seed)
    variation = Variation(prims, config)
    pop = pop + [c for name in VARIATION_OPERATORS for c in variation.apply(name, rng, pop[:2])]
    symbols = config.primitives.terminals
    for genome in pop:
        back = Genome.from_dict(json.loads(json.dumps(genome.to_dict())), symbols=symbols)
        assert back == genome and back.key == genome.key
        assert all(sympy.srepr(a) == sympy.srepr(b) for a, b in zip(back.exprs, genome.exprs))
    again = population_from_dict(json.loads(json.dumps(population_to_dict(pop))), symbols=symbols)
    assert [g.key for g in again] == [g.key for g in pop]


def _value(f, x) -> float:
    try:
        return float(f(*x))
    except (ArithmeticError, ValueError):  # e.g. 0.0**-1: both forms fail alike
        return math.nan


@SETTINGS
@given(config=configs, seed=st.integers(0, 2**32 - 1))
def test_printed_formulas_parse_back_to_the_same_function(config, seed):
    """text_to_expr reads str(expr) back (files that kept only the text): at sample points, the same
    values to the 15 printed digits (SymPy may rebuild the tree, e.g. distribute 0.5*(x - 1))."""
    rng, prims, pop = _population(config, seed)
    variation = Variation(prims, config)
    pop = pop + [c for name in VARIATION_OPERATORS for c in variation.apply(name, rng, pop[:2])]
    symbols = config.primitives.terminals
    points = np.random.default_rng(seed).uniform(-3.0, 3.0, (4, len(symbols)))
    for genome in pop:
        for expr in genome.exprs:
            back = text_to_expr(str(expr), symbols)
            assert back.free_symbols <= expr.free_symbols, (expr, back)
            f = sympy.lambdify([sympy.Symbol(n, real=True) for n in symbols], expr, LAMBDIFY_MODULES)
            g = sympy.lambdify([sympy.Symbol(n, real=True) for n in symbols], back, LAMBDIFY_MODULES)
            for x in points:
                a, b = _value(f, x), _value(g, x)
                assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9) or (math.isnan(a) and math.isnan(b)), expr


def test_a_printed_product_that_sympy_distributes_parses_to_the_same_value():
    # the GP keeps 0.0685*(sin(...) - 0.288) whole; parsing its text lets SymPy distribute the number
    phi = sympy.Symbol("phi", real=True)
    expr = sympy.Mul(0.0685, sympy.sin(phi - 0.168) - 0.288, evaluate=False) * sympy.sin(phi - 2.38)
    back = text_to_expr(str(expr), ["phi"])
    for x in (-2.0, 0.3, 1.7):
        assert math.isclose(float(back.subs(phi, x)), float(expr.subs(phi, x)), rel_tol=1e-12)


@pytest.mark.parametrize("text, message", [
    ("__import__('os')", "not a number, a symbol or an operator"), ("phi.real", "not a number"),
    ("exp(phi)", "unknown operator 'exp'"), ("phi**0.5", "integer exponent"), ("roll*phi", "unknown symbol 'roll'"),
    ("sin(phi", "not a formula"), ("(" * 300 + "phi" + ")" * 300, "not a formula|deeper than"),
    ("-" * 300 + "phi", "deeper than"), ("1e999", "non-finite"),
])
def test_text_that_is_not_a_formula_of_the_table_is_refused(text, message):
    with pytest.raises(FormatError, match=message):
        text_to_expr(text, ["phi"])


def test_symbols_equal_the_gait_input_symbols():
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=True, erc_probability=0.0,
                                                   feedback_probability=0.5), population_size=40)
    _, _, pop = _population(config, 3, count=40)
    used = set().union(*(e.free_symbols for g in pop for e in g.exprs))
    assert used and used <= set(INPUT_SYMBOLS)


finite = st.floats(min_value=-1e300, max_value=1e300, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(a=finite, b=finite)
def test_protected_operators_stay_finite(a, b):
    assert math.isfinite(py_pdiv(a, b))
    assert math.isfinite(py_bell(a)) and 0.0 < py_bell(a) <= 1.0
    assert math.isfinite(math.tanh(a))
    # The SymPy forms fold numbers with the same semantics.
    assert math.isfinite(float(pdiv(sympy.Float(a), sympy.Float(b))))
    assert math.isfinite(float(bell(sympy.Float(a))))


def test_pdiv_protects_near_zero_denominators():
    assert py_pdiv(3.0, 0.0) == 1.0 and py_pdiv(3.0, 1e-9) == 1.0 and py_pdiv(3.0, 2.0) == 1.5


def test_sizes_and_depths_are_measured_on_the_canonical_tree():
    x = sympy.Symbol("x", real=True)
    # x*x canonicalises to Pow(x, 2): 3 nodes, depth 1; a - b is Add(a, Mul(-1, b)).
    assert (tree_size(x * x), tree_depth(x * x)) == (3, 1)
    assert (tree_size(x - sympy.sin(x)), tree_depth(x - sympy.sin(x))) == (6, 3)
    config = GPConfig(slots=("y",), primitives=PrimitiveSet(variables=("x",)), max_depth=2, max_size=5,
                      init_depth=(1, 2))
    prims = Primitives(config.primitives)
    assert check_expr(x - sympy.sin(x), prims.terminals, config.max_size, config.max_depth) is not None


@pytest.mark.parametrize("bad", [{"variables": "x"}, {"functions": {"pow": 1.0}},
                                 {"functions": {"exec": 1.0}}, {"erc_range": (1.0, -1.0)},
                                 {"variables": ("sin",)}])
def test_bad_primitive_sets_are_rejected_with_a_fix(bad):
    with pytest.raises(ValueError):
        PrimitiveSet(**bad)


# Parents in the shape of the hand-tuned CPG, with constants at full precision (no 3-digit value hides a
# re-rounding): per slot a*bell(phi - b) + c*sin(k*phi + d).
full = st.builds(lambda v, sign: sign * (v + math.pi * 1e-7), st.floats(min_value=0.01, max_value=3.0),
                 st.sampled_from([-1.0, 1.0]))
cpg_slots = st.lists(st.tuples(full, full, full, full, st.integers(1, 3)), min_size=len(GAIT_SLOTS),
                     max_size=len(GAIT_SLOTS))


def _cpg_parent(params) -> Genome:
    # harmonics k up to 3: sentences of the motion grammar, not of the stride grammar (tested below on its own)
    phi = INPUT_SYMBOLS[0]
    return Genome(GAIT_SLOTS, tuple(a * bell(phi - b) + c * sympy.sin(k * phi + d) for a, b, c, d, k in params))


def _the_changed_slot(parent, child):
    """The index of the one slot that differs; every other slot identical bit for bit (srepr)."""
    changed = [i for i, (old, new) in enumerate(zip(parent.exprs, child.exprs)) if sympy.srepr(old) != sympy.srepr(new)]
    assert len(changed) == 1, f"expected exactly one changed slot, got {len(changed)}: {child}"
    return changed[0]


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), head=st.sampled_from(["add", "mul", "sub"]), params=cpg_slots,
       grammar=st.sampled_from(["motion", "none"]), feedback=st.booleans())
@example(seed=655, head="add", params=[(-1.0000003141592653,) * 4 + (1,)] * 5, grammar="motion", feedback=True)
# x - phi put where phi + c was: phi + (c - phi) folds to c, sin(c) to a number (caught with its neighbours)
@example(seed=40560, head="sub", params=[(-1.0000003141592653,) * 4 + (1,)] * 4 + [(-1.0000003141592653,) * 3
         + (-2.0000003141592653, 1)], grammar="none", feedback=False)
def test_insertion_keeps_the_formula_and_adds_exactly_one_term_or_factor(seed, head, params, grammar, feedback):
    # Only ``head`` joins, and the new operand is one leaf of the construction (a primitive or a
    # sensory input in the grammar, the phase or an input untyped; no constants, which SymPy would
    # fold into the parent's): the child is the parent with one subtree x replaced by head(x, t) or head(t, x).
    functions = {head: 1.0, "sin": 1.0, "bell": 1.0}
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback, erc_probability=0.0, functions=functions,
                                                   grammar=grammar),
                      population_size=4, mutation_depth=1, max_size=60, max_depth=12)
    prims = Primitives(config.primitives)
    variation = Variation(prims, config)
    parent = _cpg_parent(params)
    child = variation.apply("insertion", np.random.default_rng(seed), [parent])[0]
    index = _the_changed_slot(parent, child)
    old, new = parent.exprs[index], child.exprs[index]
    op = OPERATOR_BY_NAME[head]
    # The inserted operand t is one of the child's symbols or primitives.
    leaves_of_construction = {t for t in sympy.preorder_traversal(new)
                              if t.is_Symbol or (t.args and "phase" in operator_of(t).arg_types)}
    # SymPy writes an odd primitive of a negatable argument as its negation, sin(phi - c) as
    # -sin(c - phi), so the leaf inserted may show in the child only with its argument negated.
    leaves_of_construction |= {t.func(*(-a for a in t.args)) for t in leaves_of_construction if len(t.args) == 1}
    internal, leaves = variation.points(old)
    explained = [(path, t) for path, kind in internal + leaves if kind == "value" for t in leaves_of_construction
                 for built in (op.build(subtree_at(old, path), t), op.build(t, subtree_at(old, path)))
                 if sympy.srepr(replace_at(old, path, built)) == sympy.srepr(new)]
    assert explained, f"{new} is not {old} with one term or factor {head}-ed to one of its subtrees"
    # What it had is still there: the subtree that got the term, and every constant, bit for bit.
    path, _ = explained[0]
    x = subtree_at(old, path)
    # (a sum joined by add, or a product by mul, is flattened into the child's; t - x negates x)
    kept = {float(f) for f in new.atoms(sympy.Float)}
    kept |= {-v for v in kept}
    # The one way SymPy's canonical form takes a constant x away: x*t beside a like term m*t
    # (phi + x becomes phi + x*phi = (1 + x)*phi); then x lives on in the coefficient m + x.
    folded = (head == "mul" and x.is_Float and not new.has(x)
              and any(abs(v - (m + float(x))) <= 1e-12 * max(1.0, abs(v)) for v in kept for m in range(-3, 4)))
    assert new.has(x) or new.has(-x) or x.func == op.sympy_func or folded
    lost = {float(x)} if folded else set()
    assert {float(f) for f in old.atoms(sympy.Float)} - lost <= kept
    assert prims.check(new, config) is None


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans(), params=cpg_slots,
       grammar=st.sampled_from(["motion", "none"]))
def test_a_reflex_adds_exactly_one_gain_times_one_sensory_input(seed, feedback, params, grammar):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback, grammar=grammar), population_size=4)
    prims = Primitives(config.primitives)
    parent = _cpg_parent(params)
    child = Variation(prims, config).apply("reflex", np.random.default_rng(seed), [parent])[0]
    if not feedback:
        assert child == parent and all(sympy.srepr(a) == sympy.srepr(b) for a, b in zip(parent.exprs, child.exprs))
        return
    index = _the_changed_slot(parent, child)
    old, new = parent.exprs[index], child.exprs[index]
    term = new - old  # the parents have no sensory term, so SymPy cancels the old formula exactly
    (sensor,) = term.free_symbols
    gain = term / sensor
    assert str(sensor) in FEEDBACK_INPUTS and gain.is_Float and gain != 0
    assert sympy.srepr(new) == sympy.srepr(old + gain * sensor)  # the old formula's constants bit for bit
    assert prims.check(new, config) is None


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), params=cpg_slots, grammar=st.sampled_from(["motion", "none"]))
def test_constant_perturbation_changes_one_constant_and_keeps_full_precision(seed, params, grammar):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, grammar=grammar), population_size=4)
    parent = _cpg_parent(params)
    child = Variation(Primitives(config.primitives), config).apply(
        "constant_perturbation", np.random.default_rng(seed), [parent])[0]
    index = _the_changed_slot(parent, child)
    old, new = [Counter(float(f) for f in sympy.preorder_traversal(e) if f.is_Number)
                for e in (parent.exprs[index], child.exprs[index])]
    assert sum(old.values()) == sum(new.values()) and sum((old - new).values()) == 1  # one moved, the others exact
    (moved,) = new - old
    assert moved != float(f"{moved:.2e}")  # not rounded to 3 digits


def test_the_rounding_engine_of_old_runs_still_rounds_what_a_variation_touches():
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, grammar="none"), population_size=4, round_offspring=True)
    parent = _cpg_parent([(0.7866666666666666, 1.7470000000000001, 0.7466666666666667, 1.34, 1)] * 5)
    child = Variation(Primitives(config.primitives), config).apply(
        "constant_perturbation", np.random.default_rng(0), [parent])[0]
    index = _the_changed_slot(parent, child)
    assert all(float(f) == float(f"{float(f):.2e}") for f in child.exprs[index].atoms(sympy.Float))
    assert GPConfig.from_dict({k: v for k, v in config.to_dict().items() if k != "round_offspring"}).round_offspring


@settings(max_examples=60, deadline=None)
@given(values=st.lists(st.floats(min_value=-1e100, max_value=1e100, allow_nan=False, allow_infinity=False),
                       min_size=5, max_size=5))
def test_full_precision_constants_round_trip_exactly(values):
    phi = INPUT_SYMBOLS[0]
    genome = Genome(GAIT_SLOTS, tuple(v * sympy.sin(phi + 0.1 + 0.2) for v in values))
    back = Genome.from_dict(json.loads(json.dumps(genome.to_dict())), symbols=("phi",))
    assert all(sympy.srepr(a) == sympy.srepr(b) for a, b in zip(back.exprs, genome.exprs))
    assert [float(e.args[0]) if e.is_Mul else float(e) for e in back.exprs] == [
        float(e.args[0]) if e.is_Mul else float(e) for e in genome.exprs]


# The stride grammar's genomes, random and varied, oscillate at the stride frequency: checked on what a
# formula computes (its harmonics over one stride at fixed inputs), not on how the grammar reads it.

def _stride_harmonics(expr, inputs: dict) -> set:
    """The harmonics of the stride a formula carries at fixed sensory inputs (indices 1..31 of 64 samples)."""
    phi = INPUT_SYMBOLS[0]
    fn = sympy.lambdify([phi], expr.subs(inputs), modules=LAMBDIFY_MODULES)
    samples = np.array([float(fn(x)) for x in np.arange(64) * 2 * math.pi / 64])
    spectrum = np.abs(np.fft.rfft(samples))[1:32] / 64
    return {n + 1 for n, c in enumerate(spectrum) if c > 1e-9 * max(1.0, np.abs(samples).max())}


def _obeys_the_stride_rule(expr) -> bool:
    phi = INPUT_SYMBOLS[0]
    for node in sympy.preorder_traversal(expr):
        if node.func in (sympy.sin, sympy.cos, bell):
            ks = {t.as_coeff_Mul()[0] for t in sympy.Add.make_args(node.args[0]) if t.has(phi)}
            if ks not in ({1}, {-1}):
                return False
        elif node.is_Mul and sum(a.has(phi) for a in node.args) > 1:
            return False
        elif node.is_Pow and node.args[0].has(phi):
            return False
    return sum(1 for n in sympy.preorder_traversal(expr) if n.func is bell) <= 1


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans(), max_size=st.integers(8, 40))
def test_random_and_varied_stride_genomes_never_shorten_the_stride(seed, feedback, max_size):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback, grammar="stride"), population_size=8,
                      max_depth=7, max_size=max_size, init_depth=(1, 2))
    rng, prims, pop = _population(config, seed)
    variation = Variation(prims, config)
    inputs = {sympy.Symbol(n, real=True): 0.1 * (i + 1) for i, n in enumerate(FEEDBACK_INPUTS)}
    for _ in range(3):
        for genome in pop:
            for expr in genome.exprs:
                assert _obeys_the_stride_rule(expr), expr
                harmonics = _stride_harmonics(expr, inputs)
                # a constant, or a formula whose period is the stride: its harmonics have no common factor
                assert not harmonics or math.gcd(*harmonics) == 1, (expr, sorted(harmonics))
        pop = [c for name in VARIATION_OPERATORS
               for c in variation.apply(name, rng, [pop[int(rng.integers(len(pop)))], pop[int(rng.integers(len(pop)))]])]


def test_the_motion_grammar_does_shorten_the_stride_so_the_check_can_fail():
    phi = INPUT_SYMBOLS[0]
    for expr in (-0.202 * sympy.sin(3 * phi) + 0.0648 * sympy.cos(3 * phi), bell(phi) + bell(phi - math.pi),
                 sympy.sin(phi) * sympy.cos(phi)):
        harmonics = _stride_harmonics(expr, {})
        assert not _obeys_the_stride_rule(expr) and math.gcd(*harmonics) > 1, expr

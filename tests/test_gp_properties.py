"""Property tests of the GP's trees, variation operators, serialization and protected operators."""

import json
import math

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symgait.gait import INPUT_SYMBOLS
from symgait.gp import (VARIATION_OPERATORS, Genome, GPConfig, Primitives, PrimitiveSet, Variation,
                        check_expr, population_from_dict, population_to_dict, ramped_half_and_half,
                        tree_depth, tree_size)
from symgait.operators import bell, pdiv, py_bell, py_pdiv
from symgait.sensors import FEEDBACK_INPUTS

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

configs = st.builds(
    lambda feedback, max_depth, max_size, erc: GPConfig(
        primitives=PrimitiveSet.gait(feedback=feedback, erc_probability=erc),
        population_size=8, max_depth=max_depth, max_size=max_size, init_depth=(1, min(3, max_depth)),
        mutation_depth=3),
    feedback=st.booleans(), max_depth=st.integers(2, 8), max_size=st.integers(4, 40),
    erc=st.sampled_from([0.0, 0.3, 0.8]),
)


def _population(config, seed, count=6):
    rng = np.random.default_rng(seed)
    prims = Primitives(config.primitives)
    return rng, prims, ramped_half_and_half(rng, prims, config, count)


def _assert_valid(genome, config, prims):
    assert genome.slots == config.slots
    for expr in genome.exprs:
        assert check_expr(expr, prims.terminals, config.max_size, config.max_depth) is None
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
@given(seed=st.integers(0, 2**32 - 1), max_depth=st.integers(2, 8))
def test_feedback_off_never_yields_sensory_symbols(seed, max_depth):
    config = GPConfig(primitives=PrimitiveSet.gait(feedback=False, erc_probability=0.1),
                      population_size=8, max_depth=max_depth, init_depth=(1, min(4, max_depth)))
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


def test_symbols_equal_the_gait_input_symbols():
    config = GPConfig(primitives=PrimitiveSet.gait(feedback=True, erc_probability=0.0,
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


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), head=st.sampled_from(["add", "mul"]))
def test_insertion_keeps_the_formula_and_adds_a_term_or_a_factor(seed, head):
    # constants only as new leaves and one function, so the child's form is known: sin(phi) + c or c*sin(phi)
    phi = INPUT_SYMBOLS[0]
    config = GPConfig(primitives=PrimitiveSet.gait(erc_probability=1.0, functions={head: 1.0}),
                      population_size=4, mutation_depth=1, internal_node_bias=1.0)
    prims = Primitives(config.primitives)
    parent = Genome(config.slots, tuple(sympy.sin(phi) for _ in config.slots))
    child = Variation(prims, config).apply("insertion", np.random.default_rng(seed), [parent])[0]
    changed = [(old, new) for old, new in zip(parent.exprs, child.exprs) if old != new]
    assert len(changed) <= 1
    for old, new in changed:
        rest = (new - old) if head == "add" else (new / old)
        assert rest.is_Number and rest != (0 if head == "add" else 1), new


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans())
def test_a_reflex_adds_one_gain_times_one_sensory_input(seed, feedback):
    phi = INPUT_SYMBOLS[0]
    config = GPConfig(primitives=PrimitiveSet.gait(feedback=feedback), population_size=4)
    prims = Primitives(config.primitives)
    parent = Genome(config.slots, tuple(0.5 * sympy.sin(phi) for _ in config.slots))
    child = Variation(prims, config).apply("reflex", np.random.default_rng(seed), [parent])[0]
    changed = [(old, new) for old, new in zip(parent.exprs, child.exprs) if old != new]
    if not feedback:
        assert not changed
        return
    assert len(changed) <= 1  # a zero gain (an ERC rounded to 0) changes nothing
    for old, new in changed:
        term = new - old
        (sensor,) = term.free_symbols
        assert str(sensor) in FEEDBACK_INPUTS and (term / sensor).is_Number

"""The motion-primitive grammar: what is a sentence, that its commands never jump at a stride boundary,
that generation and variation keep to it, that the hand-tuned gaits are sentences, and that old
(untyped, rounding) runs load and continue exactly as before."""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from symgait.gp import (VARIATION_OPERATORS, Genome, GPConfig, GPEngine, Primitives, PrimitiveSet, Variation,
                        evolve, ramped_half_and_half)
from symgait.gp.bench import hash_fitness
from symgait.operators import bell, pdiv
from symgait.serialize import FormatError
from symgait.sim.observation import N_SENSORS
from symgait.walking import (FEEDBACK_INPUTS, INPUT_SYMBOLS, PHASE, FormulaController, WalkTask, gait_from_formulas,
                             genome_from_gait, phases)

GAIT = {"phase": PHASE, "inputs": FEEDBACK_INPUTS}  # the walking task's terminal names (PrimitiveSet.gait)

PHI = INPUT_SYMBOLS[0]
PITCH, ROLL = (sympy.Symbol(n, real=True) for n in ("pitch", "roll"))
ROOT = Path(__file__).resolve().parent.parent
GRAMMAR = Primitives(PrimitiveSet.gait(**GAIT, feedback=True)).grammar


@pytest.mark.parametrize("expr", [
    sympy.sin(PHI), 0.5 * sympy.cos(2 * PHI - 1.25), 0.787 * bell(PHI - 1.747) + 0.2 * PITCH,
    sympy.sin(PHI + 0.3 * PITCH - 1.0), sympy.sin(-3 * PHI + 0.1), pdiv(sympy.sin(PHI), PITCH),
    sympy.sin(PHI) ** 2, sympy.tanh(sympy.sin(PHI) + ROLL), sympy.Float(0.25), PITCH * bell(PHI),
])
def test_sentences(expr):
    assert GRAMMAR.why_not(expr) is None


@pytest.mark.parametrize("expr, why", [
    (PHI, "outside a primitive"), (0.15 * PHI ** 2, "outside a primitive"), (sympy.tanh(PHI), "outside a primitive"),
    (sympy.sin(PHI ** 2), "argument"), (sympy.sin(1.5 * PHI), "argument"), (sympy.cos(4 * PHI), "argument"),
    (sympy.sin(PHI * PITCH), "argument"), (pdiv(1, sympy.sin(PHI)), "must not depend on the phase"),
    (sympy.sin(PITCH), "argument"), (bell(PHI + sympy.sin(PHI)), "argument"),
    (sympy.Pow(sympy.sin(PHI), -1), "positive integer exponent"),
])
def test_formulas_that_jump_or_are_not_periodic_are_not_sentences(expr, why):
    assert why in GRAMMAR.why_not(expr)


@pytest.mark.parametrize("name", ["baseline", "cpg-short", "cpg-short-fb"])
@pytest.mark.parametrize("scaled", [False, True])
def test_the_hand_tuned_gaits_are_sentences_and_seed_without_translation(name, scaled):
    from symgait.walking import hand_tuned_spec
    from symgait.evolution import settings_from_preset

    spec = hand_tuned_spec(name)
    settings = settings_from_preset("quick", population=8, seed_gait=name, feedback=spec.uses_feedback,
                                    scaled_inputs=scaled)
    assert settings.gp.primitives.grammar == "stride"
    seed = genome_from_gait(settings.task, spec)
    for expr in seed.values():
        assert GRAMMAR.why_not(expr) is None, expr
    engine = GPEngine(config=settings.gp, seed=0, initial=[seed])
    assert engine.population[0] == Genome.from_formulas(seed, settings.gp.slots)


def test_a_seed_that_is_not_a_sentence_is_a_clear_error():
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT), population_size=4)
    with pytest.raises(ValueError, match="slot 'knee' is not a sentence of the motion grammar.*outside a primitive"):
        GPEngine(config=config, seed=0, initial=[{"knee": 0.15 * PHI ** 2}])
    untyped = GPConfig(primitives=PrimitiveSet.gait(**GAIT, grammar="none"), population_size=4)
    GPEngine(config=untyped, seed=0, initial=[{"knee": 0.15 * PHI ** 2}])
    # ... and so is a checkpoint whose population breaks the grammar
    engine = GPEngine(config=config, seed=0)
    state = json.loads(json.dumps(engine.to_state()))
    state["population"][0][2] = ["mul", 0.15, ["pow", "phi", 2]]
    with pytest.raises(FormatError, match="genome 0 slot 'knee'.*outside a primitive"):
        GPEngine.from_state(state)


def _grammar_genomes(seed: int, feedback: bool, rounds: int = 2) -> list[Genome]:
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback), population_size=8, max_depth=7,
                      max_size=35, init_depth=(1, 3))
    return _genomes_and_offspring(config, seed, size=6, rounds=rounds)


def _genomes_and_offspring(config: GPConfig, seed: int, *, size: int, rounds: int) -> list[Genome]:
    """A random population of ``config`` and ``rounds`` generations of every operator's children."""
    rng = np.random.default_rng(seed)
    prims = Primitives(config.primitives)
    pop = ramped_half_and_half(rng, prims, config, size)
    variation = Variation(prims, config)
    out = list(pop)
    for _ in range(rounds):  # the operators' children too, and their children's
        pop = [c for name in VARIATION_OPERATORS
               for c in variation.apply(name, rng, [pop[int(rng.integers(len(pop)))], pop[int(rng.integers(len(pop)))]])]
        out += pop
    return out


def _around(t0: float) -> tuple[float, float]:
    """Times a few ulps before and after t0 (where the phase of one leg wraps from 2 pi to 0)."""
    return math.nextafter(math.nextafter(t0, 0.0), 0.0), math.nextafter(math.nextafter(t0, math.inf), math.inf)


def _jump(genome: Genome, obs: np.ndarray, task: WalkTask) -> float:
    """The largest change of a target and of a formula value across the left and right legs' stride boundaries."""
    spec = gait_from_formulas(task, genome.exprs)
    controller = FormulaController(spec)
    f = {dof: sympy.lambdify(INPUT_SYMBOLS, spec.formula(dof), modules=["math", {"bell": lambda x: math.exp(
        4.0 * (math.cos(x) - 1.0)), "pdiv": lambda a, b: a / b if abs(b) > 1e-6 else 1.0}]) for dof in spec.formulas}
    T = task.stride_duration
    worst = 0.0
    for side, t0 in ((0, 4 * T), (1, 4.5 * T)):  # after the ramp; left wraps at n*T, right at (n + 1/2)*T
        before, after = _around(t0)
        phi_before, phi_after = phases(before, T)[side], phases(after, T)[side]
        assert phi_before > 6.28 and phi_after < 1e-12  # these times do straddle the wrap
        worst = max(worst, float(np.max(np.abs(controller.step(before, obs) - controller.step(after, obs)))))
        inputs = [0.3, -0.2, 0.5, -0.4, 0.6, 0.4, 0.01, -0.02]  # fixed per-leg sensory values
        for dof, fn in f.items():
            a, b = fn(phi_before, *inputs), fn(phi_after, *inputs)
            worst = max(worst, abs(a - b) / max(1.0, abs(a)))
    return worst


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans(),
       obs=st.lists(st.floats(-1.0, 1.0), min_size=N_SENSORS, max_size=N_SENSORS))
def test_commands_of_grammar_genomes_never_jump_at_a_stride_boundary(seed, feedback, obs):
    task = WalkTask(name="flat")
    for genome in _grammar_genomes(seed, feedback):
        assert _jump(genome, np.array(obs), task) <= 1e-9, genome


def test_the_boundary_check_sees_the_jump_of_an_untyped_formula():
    task = WalkTask(name="flat")
    jumpy = Genome(task.evolved_dofs, (0, 0, sympy.tanh(PHI), 0, 0))
    assert _jump(jumpy, np.zeros(N_SENSORS), task) > 0.1


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans())
def test_every_operator_keeps_the_types_and_does_something(seed, feedback):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback), population_size=8, max_depth=7,
                      max_size=35, init_depth=(1, 2))
    rng = np.random.default_rng(seed)
    prims = Primitives(config.primitives)
    variation = Variation(prims, config)
    pop = ramped_half_and_half(rng, prims, config, 8)
    changed = dict.fromkeys(VARIATION_OPERATORS, 0)
    for _ in range(6):
        for name in VARIATION_OPERATORS:
            parents = [pop[int(rng.integers(len(pop)))], pop[int(rng.integers(len(pop)))]]
            for child, parent in zip(variation.apply(name, rng, parents), parents):
                for expr in child.exprs:
                    assert prims.check(expr, config) is None, (name, expr)
                changed[name] += child != parent
                pop[int(rng.integers(len(pop)))] = child
    idle = {"reproduction"} | (set() if feedback else {"reflex"})
    # slot_swap of parents that agree in the slots it swaps copies them (a converged population's
    # draws often do): what it does is tested on parents that differ, below.
    assert all(changed[name] > 0 for name in VARIATION_OPERATORS if name not in idle | {"slot_swap"}), changed
    assert all(changed[name] == 0 for name in idle)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), feedback=st.booleans())
def test_slot_swap_of_parents_differing_in_every_slot_makes_two_new_genomes(seed, feedback):
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=feedback), population_size=8, max_depth=7,
                      max_size=35, init_depth=(1, 2))
    rng = np.random.default_rng(seed)
    prims = Primitives(config.primitives)
    pop = ramped_half_and_half(rng, prims, config, 8)
    a = pop[0]
    b = next((g for g in pop[1:] if all(sympy.srepr(x) != sympy.srepr(y) for x, y in zip(a.exprs, g.exprs))), None)
    assume(b is not None)
    children = Variation(prims, config).apply("slot_swap", rng, [a, b])
    for child in children:
        assert child != a and child != b
        assert all(prims.check(expr, config) is None for expr in child.exprs)
        # every slot comes whole from one parent, and each parent's slot goes to exactly one child
        assert all(x in (ea, eb) for x, ea, eb in zip(child.exprs, a.exprs, b.exprs))
    assert all({x, y} == {ea, eb} for x, y, ea, eb in zip(children[0].exprs, children[1].exprs, a.exprs, b.exprs))


def test_the_mode_is_saved_with_the_config_and_old_configs_read_as_untyped_and_rounding():
    config = GPConfig(primitives=PrimitiveSet.gait(**GAIT), population_size=4)
    data = json.loads(json.dumps(config.to_dict()))
    assert data["primitives"]["grammar"] == "motion" and data["round_offspring"] is False
    assert GPConfig.from_dict(data) == config
    del data["primitives"]["grammar"], data["primitives"]["max_harmonic"], data["round_offspring"]
    old = GPConfig.from_dict(data)
    assert old.primitives.grammar == "none" and old.round_offspring is True
    with pytest.raises(ValueError, match="grammar must be one of"):
        PrimitiveSet.gait(**GAIT, grammar="typed")
    with pytest.raises(ValueError, match="needs the phase"):
        PrimitiveSet(variables=(), feedback=True, feedback_variables=("pitch",), grammar="motion")
    # the task names the phase; the engine takes the first variable as it
    assert str(Primitives(PrimitiveSet.gait(phase="theta", inputs=("pitch",))).grammar.phase) == "theta"


# What the engine before the grammar and full-precision constants (commit 8be08fd) gives when it continues
# these committed checkpoints for 3 generations under hash_fitness: a digest of the population, the RNG
# state and the hall of fame.
_OLD_ENGINE_DIGESTS = {"runs/open-s0": "207098799a2a9440", "runs/reflexfb-s0": "02a3d02a38abcd6f",
                       "scratch/runs/feedback-s2": "8ba65fe22dd091c1"}


@pytest.mark.parametrize("run", sorted(_OLD_ENGINE_DIGESTS))
def test_old_checkpoints_load_untyped_and_continue_bit_identically(run):
    path = ROOT / "results" / "archive" / "velocity-servo-0" / run / "checkpoint.json"
    state = json.loads(path.read_text(encoding="utf-8"))
    engine = GPEngine.from_state(state)
    assert engine.config.primitives.grammar == "none" and engine.config.round_offspring
    again = json.loads(json.dumps(engine.to_state()))
    for key in ("population", "rng", "hall_of_fame", "cache"):
        assert again[key] == state[key], key  # re-saved exactly (full-precision floats included)
    evolve(hash_fitness, engine=engine, generations=engine.generation + 3)
    s = engine.to_state()
    data = [s["population"], s["rng"], [(e["genome"], e["fitness"]) for e in s["hall_of_fame"]]]
    assert hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16] == _OLD_ENGINE_DIGESTS[run]


def test_with_sensory_leaves_the_gait_grammar_divides_by_nothing():
    # a sensory divisor crosses zero: a pole that turns sensor noise into bang-bang hip commands
    from symgait.evolution import settings_from_preset

    uses_pdiv = lambda genomes: any(e.has(pdiv) for g in genomes for e in g.exprs)  # noqa: E731
    closed = settings_from_preset("quick", feedback=True).gp
    opened = settings_from_preset("quick").gp
    assert dict(closed.primitives.functions)["pdiv"] == 0 < dict(opened.primitives.functions)["pdiv"]
    for seed in range(3):
        assert not uses_pdiv(_genomes_and_offspring(closed, seed, size=40, rounds=3))
    assert uses_pdiv(_genomes_and_offspring(opened, 0, size=40, rounds=3))  # the check sees pdiv where the set has it


def test_a_bell_of_an_infinite_phase_is_nan_in_sympy_and_python_as_in_c():
    """cos(inf) is NaN in C; SymPy and Python must agree rather than raise (hypothesis drew bell(1/0))."""
    from symgait.operators import bell, py_bell

    for x in (sympy.oo, -sympy.oo, sympy.zoo, sympy.nan):
        assert bell(x) is sympy.nan
    assert math.isnan(py_bell(math.inf)) and math.isnan(py_bell(-math.inf)) and math.isnan(py_bell(math.nan))
    assert py_bell(0.0) == 1.0 and float(bell(sympy.Float(0.5))) == py_bell(0.5)


# The stride grammar: a formula oscillates at the stride frequency only.

from symgait.gp._grammar import Grammar  # noqa: E402 - the class itself, for the stride mode's checks

tanh = sympy.tanh

STRIDE = Grammar(PHASE, 1, stride=True)


@pytest.mark.parametrize("expr, why", [
    (sympy.sin(3 * PHI) + 0.2, "has the fundamental only"),                        # the old model's evolved hips
    (sympy.sin(PHI + 1) * sympy.cos(PHI), "multiplies phase atoms"),        # sin(2 phi + 1)/2 + sin(1)/2
    (sympy.sin(PHI + 0.5) ** 2, "multiplies phase atoms"),
    (bell(PHI) + bell(PHI - 3.14159), "more than one bell"),                # a bump every half stride
    (tanh(bell(PHI - 1) + 0.3 * bell(PHI + 2)), "more than one bell"),
])
def test_the_stride_grammar_refuses_what_changes_the_stride_frequency(expr, why):
    assert why in STRIDE.why_not(expr)
    assert GRAMMAR.why_not(expr) is None  # the motion grammar took them all


@pytest.mark.parametrize("expr", [
    0.3 * sympy.sin(PHI + 1) - 0.2 * sympy.cos(PHI - 0.4) + 0.5 * bell(PHI - 1.7),
    tanh(2 * sympy.sin(PHI)) * ROLL + pdiv(sympy.cos(PHI + 0.2), 0.7),
    sympy.sin(PHI + 0.5 + 0.1 * ROLL) * (1 + ROLL),                         # a bounded sensory phase shift
])
def test_the_stride_grammar_keeps_sums_and_phase_free_factors_of_the_stride_atoms(expr):
    assert STRIDE.why_not(expr) is None


def test_the_stride_grammar_is_saved_with_the_run_and_old_runs_keep_theirs():
    from symgait.evolution import EvolveSettings, settings_from_preset

    settings = settings_from_preset("quick", population=4)
    assert settings.gp.primitives.grammar == "stride" and settings.gp.primitives.max_harmonic == 1
    saved = settings.to_dict()
    assert saved["gp"]["primitives"]["grammar"] == "stride"
    assert EvolveSettings.from_dict(saved) == settings
    # a run of the motion grammar keeps it, and its 3rd-harmonic genomes still parse under it
    motion = settings_from_preset("quick", population=4, grammar="motion")
    engine = GPEngine(config=motion.gp, seed=0, initial=[{dof: -0.202 * sympy.sin(3 * PHI) for dof in motion.gp.slots}])
    assert GPConfig.from_dict(json.loads(json.dumps(motion.gp.to_dict()))).primitives.grammar == "motion"
    assert engine.population[0]["hip_pitch"] == -0.202 * sympy.sin(3 * PHI)
    with pytest.raises(ValueError, match="max_harmonic must be 1"):
        PrimitiveSet.gait(**GAIT, grammar="stride", max_harmonic=3)

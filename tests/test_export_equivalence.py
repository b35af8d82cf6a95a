"""Proof that the generated code is the formula: the lambdified FormulaController, the generated
Python and the generated C give the same targets (within 1e-9; in practice bit for bit) for random
gaits and for CPG specs, on random observations including zeros, NaNs, infinities and 1e300; the
generated Python and C also report the same status flags (tests/test_export_status.py checks what
the flags mean)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from _export_helpers import (TOLERANCE, cpg_spec, extreme_observations, feedback_spec, gait_specs,
                             observations, times, within_limits)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symgait.export import (CController, compile_shared_library, controller_name, export_gait,
                            load_python_controller)
from symgait.walking import FormulaController, baseline_spec

STRICT = ("-Wall", "-Wextra", "-Werror", "-pedantic")
_counter = itertools.count()


def build_three(spec, directory):
    """(reference, generated Python, generated C); the C is compiled with warnings as errors."""
    directory = directory / f"spec{next(_counter)}"
    py_path = export_gait(spec, lang="python", out_dir=directory / "py")[0]
    c_path = export_gait(spec, lang="c", out_dir=directory / "c")[1]
    library = compile_shared_library([c_path], extra_flags=STRICT, cache=directory / "lib")
    return FormulaController(spec), load_python_controller(py_path), CController(library, controller_name(spec))


def max_difference(controllers, t, observation) -> float:
    ref, py, c = controllers
    expected = ref.step(t, observation)
    got_py = np.asarray(py.step(t, observation), dtype=float)
    got_c = c.step(t, observation)
    for q in (expected, got_py, got_c):
        assert within_limits(q), (t, observation, q)
    diff = max(float(np.abs(expected - got_py).max()), float(np.abs(expected - got_c).max()))
    assert diff <= TOLERANCE, (t, observation, expected, got_py, got_c)
    assert py.status == c.status, (t, observation, py.status, c.status)  # the same faults repaired
    return diff


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("export_equivalence")


@pytest.fixture(scope="module", params=["cpg", "baseline", "feedback"])
def fixed_three(request, build_dir):
    spec = {"cpg": cpg_spec, "baseline": baseline_spec, "feedback": feedback_spec}[request.param]()
    return build_three(spec, build_dir)


def test_fixed_specs_agree_over_a_walk(fixed_three):
    rng = np.random.default_rng(3)
    worst = 0.0
    for t in np.arange(0.0, 8.0, 0.008):
        worst = max(worst, max_difference(fixed_three, float(t), rng.normal(scale=2.0, size=45)))
    assert worst <= TOLERANCE


def test_fixed_specs_agree_on_extreme_observations(fixed_three):
    for t in (0.0, 0.5, 0.73, 1.9, 4.2, 11.0):
        for observation in extreme_observations():
            max_difference(fixed_three, t, observation)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(t=times, observation=observations)
def test_fixed_specs_agree_on_random_observations(fixed_three, t, observation):
    max_difference(fixed_three, t, observation)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(spec=gait_specs(), data=st.data())
def test_random_gaits_agree(build_dir, spec, data):
    three = build_three(spec, build_dir)
    for _ in range(6):
        max_difference(three, data.draw(times), data.draw(observations))
    for t in (spec.stand_time + 0.3, spec.stand_time + 5.0):
        for observation in extreme_observations():
            max_difference(three, t, observation)

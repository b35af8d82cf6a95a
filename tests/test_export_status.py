"""The status and reset of generated controllers: each flag is raised exactly by its fault, in the
generated Python module, in the C library through ctypes and in the C demo harness (main.c)."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
import sympy
from _export_helpers import LOAD, PHI, ROLL, cpg_spec, feedback_spec

from symgait.export import STATUS_FLAGS, export_gait, find_compiler, load_controller
from symgait.sim.observation import N_SENSORS, sensor_index
from symgait.walking import FormulaController, GaitSpec

FLAGS = {name: value for name, value, _ in STATUS_FLAGS}
REPLACED, FAILED, CLAMPED = FLAGS["SENSOR_REPLACED"], FLAGS["FORMULA_FAILED"], FLAGS["TARGET_CLAMPED"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
POSTURE = {"hip_pitch": -0.43, "knee": 0.78, "ankle_pitch": -0.39}
WALKING = 4.0  # s: the ramp is complete


def observation(**values) -> np.ndarray:
    obs = np.zeros(N_SENSORS)
    for name, value in values.items():
        obs[sensor_index(name)] = value
    return obs


def both(spec, directory):
    """The generated Python module and the compiled C (ctypes) of spec."""
    py = load_controller(export_gait(spec, lang="python", out_dir=directory / "py")[0])
    c = load_controller(export_gait(spec, lang="c", out_dir=directory / "c")[1], cache=directory / "lib")
    return py, c


# (gait, time, observation, expected status)
ROLL_GAIT = GaitSpec(formulas={"hip_roll": 0.1 * ROLL + 0.05 * sympy.sin(PHI)}, posture=POSTURE, name="roll_gait")
# 0.01/roll fails where roll = 0 (ZeroDivisionError in Python, NaN in C)
FAILING_GAIT = GaitSpec(formulas={"knee": 0.01 / ROLL}, posture=POSTURE, name="failing_gait")
# the knee bends 2 rad beyond its limit at mid-swing of each leg
OVERREACH_GAIT = GaitSpec(formulas={"knee": 3.0 * sympy.sin(PHI)}, posture=POSTURE, name="overreach_gait")
# an arm held beyond its limit: clamped at every step, formulas on or off
ARM_GAIT = GaitSpec(formulas={"hip_roll": 0.05 * sympy.sin(PHI)}, posture=POSTURE, fixed={"j_shoulder_r": 9.0},
                    name="arm_gait")
# a knee posture beyond the limit, and a formula that fails where load = 0
BENT_GAIT = GaitSpec(formulas={"knee": 0.01 / LOAD}, posture={"knee": 9.0}, name="bent_gait")
CASES = [
    ("roll clean", ROLL_GAIT, WALKING, observation(roll=0.1), 0),
    ("roll nan", ROLL_GAIT, WALKING, observation(roll=math.nan), REPLACED),
    ("unread sensor nan", ROLL_GAIT, WALKING, observation(roll=0.1, acc_x=math.nan, cop_y=math.nan), 0),
    ("standing: sensors unread", ROLL_GAIT, 0.2, observation(roll=math.nan), 0),
    ("roll inf is not replaced", ROLL_GAIT, WALKING, observation(roll=math.inf), FAILED),
    ("formula fine", FAILING_GAIT, WALKING, observation(roll=0.5), 0),
    ("formula fails", FAILING_GAIT, WALKING, observation(roll=0.0), FAILED),
    ("nan read as 0 then fails", FAILING_GAIT, WALKING, observation(roll=math.nan), REPLACED | FAILED),
    ("standing: no formula", FAILING_GAIT, 0.2, observation(roll=0.0), 0),
    ("within limits", OVERREACH_GAIT, 0.6, observation(), 0),
    ("beyond the limit", OVERREACH_GAIT, 1.5 * 0.25 + 1.5 * 4, observation(), CLAMPED),
    ("arm beyond its limit, standing", ARM_GAIT, 0.0, observation(), CLAMPED),
    ("arm beyond its limit, walking", ARM_GAIT, WALKING, observation(), CLAMPED),
    ("posture beyond the limit, standing", BENT_GAIT, 0.1, observation(load_l=0.5, load_r=0.5), CLAMPED),
    ("posture beyond the limit, formula on", BENT_GAIT, WALKING, observation(load_l=0.5, load_r=0.5), CLAMPED),
    ("failed formula holds a clamped posture", BENT_GAIT, WALKING, observation(load_l=0.0, load_r=0.5),
     FAILED | CLAMPED),
]


@pytest.fixture(scope="module")
def controllers(tmp_path_factory):
    root = tmp_path_factory.mktemp("status")
    return {spec.name: (spec, *both(spec, root / spec.name))
            for spec in {case[1].name: case[1] for case in CASES}.values()}


@pytest.mark.parametrize("label, spec, t, obs, expected", CASES, ids=[c[0] for c in CASES])
def test_each_fault_raises_its_flag_in_python_and_c(controllers, label, spec, t, obs, expected):
    spec, py, c = controllers[spec.name]
    reference = FormulaController(spec).step(t, obs)
    for controller in (py, c):
        controller.reset()
        targets = np.asarray(controller.step(t, obs), dtype=float)
        np.testing.assert_array_equal(targets, reference)  # the status changes nothing of the targets
        assert controller.status == expected, (label, type(controller).__name__, controller.status)
        assert controller.status_since_reset == expected


def test_the_status_is_per_step_and_reset_clears_what_accumulated(controllers):
    _, py, c = controllers["failing_gait"]
    for controller in (py, c):
        controller.reset()
        controller.step(WALKING, observation(roll=math.nan))
        assert controller.status == REPLACED | FAILED
        controller.step(WALKING + 0.008, observation(roll=0.3))
        assert controller.status == 0  # per step: a clean step reports nothing
        assert controller.status_since_reset == REPLACED | FAILED  # ... but the episode did
        controller.reset()
        assert controller.status == 0 and controller.status_since_reset == 0
        controller.step(WALKING, observation(roll=0.3))
        assert controller.status_since_reset == 0


def test_the_overreaching_knee_is_clamped_only_while_beyond_its_limit(controllers):
    spec, py, c = controllers["overreach_gait"]
    reference = FormulaController(spec)
    flags = []
    for t in np.arange(0.0, 8.0, 0.008):
        q = reference.step(float(t), observation())
        py.step(float(t), observation())
        c.step(float(t), observation())
        assert py.status == c.status
        at_limit = any(q[i] in (lo, hi) for i, lo, hi in ((12, -0.02, 2.25), (13, -2.25, 0.03)))
        # a clamped target sits exactly on its limit (the converse need not hold)
        assert not py.status or at_limit
        flags.append(py.status)
    assert CLAMPED in flags and 0 in flags


def test_the_status_is_documented_in_the_header_and_the_docstring(tmp_path):
    py_path = export_gait(cpg_spec("doc"), lang="python", out_dir=tmp_path / "py")[0]
    header = export_gait(cpg_spec("doc"), lang="c", out_dir=tmp_path / "c")[0]
    text, h = py_path.read_text(), header.read_text()
    for name, value, doc in STATUS_FLAGS:
        assert f"#define DOC_STATUS_{name} {value}u /* {doc} */" in h
        assert f"STATUS_{name} = {value}  # {doc}" in text and f"STATUS_{name}" in text.split('"""')[1]
    assert "unsigned doc_step(doc_state *state" in h and "void doc_reset(doc_state *state);" in h
    assert "status_since_reset" in h and "def reset(self)" in text


def _demo(spec, tmp_path, *args) -> list[str]:
    paths = export_gait(spec, lang="c", out_dir=tmp_path)
    exe = tmp_path / "demo"
    subprocess.run([*find_compiler(), *STRICT, "-O2", "-o", str(exe), str(tmp_path / "main.c"), str(paths[1]),
                    "-lm"], check=True)
    return subprocess.run([str(exe), *args], capture_output=True, text=True, check=True).stdout.splitlines()


@pytest.mark.parametrize("value, expected", [("0", 0), ("nan", REPLACED), ("inf", FAILED)])
def test_the_c_harness_reports_the_status(tmp_path, value, expected):
    lines = _demo(feedback_spec(), tmp_path, value)
    statuses = [int(line.split()[1]) for line in lines[1:-1]]
    assert statuses[0] == 0  # standing: the sensors are not read yet
    assert statuses[-1] == expected
    words = lines[-1].split()
    assert words[:2] == ["status_since_reset", str(expected)]


def test_a_fault_free_gait_reports_nothing_over_a_walk(tmp_path):
    spec = cpg_spec()
    py, c = both(spec, tmp_path)
    rng = np.random.default_rng(5)
    for t in np.arange(0.0, 6.0, 0.008):
        obs = rng.normal(size=N_SENSORS)
        py.step(float(t), obs)
        c.step(float(t), obs)
    assert py.status_since_reset == 0 and c.status_since_reset == 0

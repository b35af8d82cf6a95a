"""Closed loop: a 5 s DART episode driven by the lambdified controller, the generated Python and the
generated C gives the same trajectory (CoM and joint angles within 1e-6; in practice identical)."""

from __future__ import annotations

import numpy as np
import pytest
from _export_helpers import cpg_spec, feedback_spec

from symgait.export import export_gait, load_controller
from symgait.robot import JOINT_NAMES
from symgait.sim import WorldConfig, run_episode
from symgait.walking import FormulaController

DURATION = 5.0
COLUMNS = ["t", "com_x", "com_y", "com_z", *(f"q_{j}" for j in JOINT_NAMES), *(f"target_{j}" for j in JOINT_NAMES)]


@pytest.mark.parametrize("make_spec", [cpg_spec, feedback_spec], ids=["cpg", "feedback"])
def test_three_controllers_walk_the_same_trajectory(make_spec, tmp_path, monkeypatch):
    monkeypatch.setenv("SYMGAIT_CACHE", str(tmp_path / "cache"))
    spec = make_spec()
    controllers = {
        "lambdify": FormulaController(spec),
        "python": load_controller(export_gait(spec, lang="python", out_dir=tmp_path / "py")[0]),
        "c": load_controller(export_gait(spec, lang="c", out_dir=tmp_path / "c")[1]),
    }
    results = {name: run_episode(c, WorldConfig(), DURATION) for name, c in controllers.items()}
    reference = results["lambdify"]
    assert reference.invalid is None
    ref = reference.timeseries[COLUMNS].to_numpy()
    assert ref.shape[0] > 100
    for name in ("python", "c"):
        result = results[name]
        assert result.invalid is None and result.fell == reference.fell, name
        got = result.timeseries[COLUMNS].to_numpy()
        assert got.shape == ref.shape, name
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-6, err_msg=name)
        assert result.distance == pytest.approx(reference.distance, abs=1e-6)


def test_exported_controllers_declare_the_sensors_they_read(tmp_path, monkeypatch):
    """Both exports declare the lambdified controller's sensor_inputs (so an unrecorded episode
    measures only those), and unrecorded episodes of all three stay identical."""
    monkeypatch.setenv("SYMGAIT_CACHE", str(tmp_path / "cache"))
    for make_spec in (cpg_spec, feedback_spec):
        spec = make_spec()
        lam = FormulaController(spec)
        py = load_controller(export_gait(spec, lang="python", out_dir=tmp_path / spec.name / "py")[0])
        c = load_controller(export_gait(spec, lang="c", out_dir=tmp_path / spec.name / "c")[1])
        assert py.sensor_inputs == c.sensor_inputs == lam.sensor_inputs, spec.name
        assert bool(lam.sensor_inputs) == spec.uses_feedback
        config = WorldConfig()  # randomised sensors and world
        runs = [run_episode(ctl, config, DURATION, record=False, seed=3) for ctl in (lam, py, c)]
        for got in runs[1:]:
            assert (got.distance, got.energy, got.fell) == (runs[0].distance, runs[0].energy, runs[0].fell)


def test_a_c_library_exported_before_sensor_inputs_measures_every_sensor(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMGAIT_CACHE", str(tmp_path / "cache"))
    spec = feedback_spec()
    paths = export_gait(spec, lang="c", out_dir=tmp_path / "c")
    source = paths[1]
    text = source.read_text(encoding="utf-8")
    start = text.index("_sensor_inputs(void)\n{")
    start = text.rindex("const char *", 0, start)
    end = text.index("}", start) + 1
    source.write_text(text[:start] + text[end:], encoding="utf-8")
    old = load_controller(source)
    assert old.sensor_inputs is None
    unrecorded = run_episode(old, WorldConfig(), 2.0, record=False)
    reference = run_episode(FormulaController(spec), WorldConfig(), 2.0, record=False)
    assert (unrecorded.distance, unrecorded.energy) == (reference.distance, reference.energy)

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

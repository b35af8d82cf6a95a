"""The controllers committed under generated/: each one loads (the C compiled with the real compiler) and
commands, tick by tick, what the formulas of its gait.json command, and its header states where it was scored."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from symgait.resolve import resolve_controller
from symgait.sim.observation import N_SENSORS
from symgait.walking import CURRENT_SIM_MODEL

GENERATED = Path(__file__).resolve().parent.parent / "generated"
EXPORTS = sorted(p for p in GENERATED.glob("*/*") if (p / "gait.json").is_file())


def test_generated_holds_exports_of_the_current_model():
    assert EXPORTS, "generated/ holds no export"
    for export in EXPORTS:
        header = next(p for p in export.iterdir() if p.suffix in (".h", ".py")).read_text(encoding="utf-8")
        assert f"simulation model {CURRENT_SIM_MODEL}" in " ".join(header.split()), export
        assert "Validation: walked" in header, f"{export}: not a validated gait"


@pytest.mark.parametrize("export", EXPORTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_an_export_commands_what_its_formulas_command(export, tmp_path):
    source = next(p for p in export.iterdir() if p.suffix == (".c" if export.name == "c" else ".py")
                  and p.name != "main.c")
    copy = tmp_path / source.name  # build beside a copy: generated/ stays as committed
    for path in export.iterdir():
        shutil.copy(path, tmp_path / path.name)
    code, _ = resolve_controller(str(copy))
    formulas, _ = resolve_controller(str(export / "gait.json"))
    rng = np.random.default_rng(0)
    code.reset()
    formulas.reset()
    for t in np.arange(0.0, 8.0, 0.008):  # the stand, the ramp and strides beyond it
        observation = rng.normal(0.0, 0.2, N_SENSORS)
        np.testing.assert_array_equal(code.step(t, observation), formulas.step(t, observation))

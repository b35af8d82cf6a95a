"""The study's experiments on a tiny budget: tables written, runs reused, exports identical to formulas."""

import pandas as pd
import pytest

from symgait.study import StudyConfig, run_export, run_flat, run_slopes


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    return StudyConfig(results_dir=tmp_path_factory.mktemp("results"), seeds=1, slope_seeds=1, population=4,
                       generations=1, episode=1.5, evaluation=2.0, workers=2)


def test_flat_table_compares_the_cpg_with_evolved_gaits(config):
    paths = run_flat(config)
    table = pd.read_csv(config.results_dir / "flat" / "flat.csv")
    assert list(table["controller"]) == ["baseline", "open-s0", "feedback-s0"]
    for column in ("velocity", "stride_length", "duty_factor", "cost_of_transport", "stride_cv"):
        assert column in table
    md = (config.results_dir / "flat" / "flat.md").read_text()
    assert "symgait study flat --seeds 1" in md
    assert all(p.exists() for p in paths)
    # a second call reuses the finished runs: the same table again
    before = (config.results_dir / "runs" / "open-s0" / "checkpoint.json").read_bytes()
    run_flat(config)
    assert (config.results_dir / "runs" / "open-s0" / "checkpoint.json").read_bytes() == before
    assert pd.read_csv(config.results_dir / "flat" / "flat.csv").equals(table)


def test_slopes_give_a_walkable_range_per_controller(config):
    run_slopes(config, kinds=("open",), slopes=(-4.0, 0.0, 4.0))
    ranges = pd.read_csv(config.results_dir / "slopes" / "walkable_range.csv")
    assert set(ranges["controller"]) == {"baseline", "open-s0"}
    assert (config.results_dir / "slopes" / "slopes.png").is_file()


def test_exported_study_controllers_walk_like_their_formulas(config, tmp_path):
    run_export(config, generated=tmp_path / "generated")
    check = pd.read_csv(config.results_dir / "export" / "export_check.csv")
    assert len(check) >= 2 and check["identical_to_formula"].all()

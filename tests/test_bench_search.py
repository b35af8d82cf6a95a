"""``symgait bench search`` at a tiny budget (real DART, real process pool, episodes of a few seconds)."""

from __future__ import annotations

import json

import pytest

from symgait.cli import main
from symgait.evolution.bench_search import (SearchBenchConfig, Validate, _plain_spec, bench_search, cpg_params,
                                            search_markdown)
from symgait.walking import BASELINE, baseline_spec, make_task


def test_the_peer_seeded_with_the_cpg_starts_from_the_cpg_and_every_method_reports():
    config = SearchBenchConfig(seeds=1, budget=6, duration=2.0, validation=2.5, population=4,
                               methods=("gp", "cma-cpg"), starts=("cpg",), workers=2)
    result = bench_search(config)
    assert set(result["summary"]) == {"gp/cpg", "cma-cpg/cpg"}
    cpg = Validate(make_task("flat", duration=2.5))(_plain_spec(baseline_spec()))
    assert result["cpg_velocity"] == cpg["velocity"]  # the reference is the CPG's own validation episode
    for run in result["runs"]:
        assert run["episodes"] >= 6  # the budget is spent, at most one generation past it
        assert run["trace"] and all(a["episodes"] <= b["episodes"] for a, b in zip(run["trace"], run["trace"][1:]))
        if run["episodes_to_walking"] is not None:
            assert run["episodes_to_walking"] in [t["episodes"] for t in run["trace"]]
        assert run["success"] == (not run["best_fell"] and run["best_velocity"] >= result["cpg_velocity"])
    gp = next(r for r in result["runs"] if r["method"] == "gp")
    assert gp["tuning_evaluations"] > 0 and gp["formulas"]
    cma = next(r for r in result["runs"] if r["method"] == "cma-cpg")
    assert set(cma["params"]) == {"crouch", "lean", "balance", "flexion", "flexion_phase", "compass", "compass_phase"}
    table = search_markdown(result, "symgait bench search ...")
    assert "| gp | cpg |" in table and "| cma-cpg | cpg |" in table


def test_cpg_params_keep_the_stride_duration():
    params = cpg_params([0.3, 0.0, 0.1, 0.1, 1.0, 0.1, 1.0])
    assert params.stride_duration == BASELINE.stride_duration and params.crouch == 0.3


@pytest.mark.parametrize("args, word", [(["--seeds", "0"], "--seeds"), (["--budget", "-1"], "--budget"),
                                        (["--methods", "gp,nope"], "--methods"),
                                        (["--screen", "20"], "--screen")])
def test_bad_options_are_one_line_errors(args, word, capsys):
    assert main(["bench", "search", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and word in err


def test_json_output(tmp_path, capsys):
    code = main(["bench", "search", "--seeds", "1", "--budget", "2", "--duration", "1.5", "--validation", "1.5",
                 "--methods", "cma-cpg", "--starts", "cpg", "--workers", "0", "--json", "--out", str(tmp_path)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["summary"]["cma-cpg/cpg"]["seeds"] == 1 and "trace" not in data["runs"][0]
    assert "--budget 2" in (tmp_path / "README.md").read_text()
    assert json.loads((tmp_path / "search.json").read_text())["runs"][0]["trace"]

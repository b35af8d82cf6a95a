"""``symgait bench search`` at a tiny budget (real DART, real process pool, episodes of a few seconds)."""

from __future__ import annotations

import json

import pytest


from symgait.cli import main
from symgait.evolution.bench_search import (CPGFitness, SearchBenchConfig, ValidationEpisode, bench_search, cpg_params,
                                            gait_validation, run_outcome, search_markdown, validation_task)
from symgait.serialize import gait_from_dict
from symgait.walking import BASELINE, CURRENT_SIM_MODEL, baseline_controller, baseline_spec, make_task, run_rate

# Two seeds, so that a run training on another seed's worlds (or on world 0's) shows; K = 2, N = 3.
TINY = dict(seeds=2, budget=10, duration=0.75, episodes=2, validation=1.0, validation_episodes=3, validation_seed=7,
            population=4, methods=("gp", "cma-cpg"), starts=("cpg",))


@pytest.fixture(scope="module")
def tiny():
    return bench_search(SearchBenchConfig(**TINY, workers=2))


def test_every_method_trains_on_its_seeds_worlds_and_is_validated_on_the_held_out_ones(tiny):
    from symgait.sim import WorldConfig, episode_seed

    result = tiny
    assert result["model"] == CURRENT_SIM_MODEL and result["training_worlds"] == 2
    assert result["validation_worlds"] == [episode_seed(7, 0, k) for k in range(3)]
    # The reference is the CPG on the held-out worlds, whole episodes, as `simulate --episodes` runs them.
    rate = run_rate(baseline_controller(), WorldConfig(), 1.0, episodes=3, seed=7)
    cpg = result["cpg"]
    assert (cpg["walked"], cpg["episodes"], cpg["falls"]) == (rate.successes, 3, sum(r.fell for r in rate.results))
    assert cpg["mean_velocity"] == pytest.approx(sum(r.velocity for r in rate.results) / 3, abs=1e-12)
    assert set(result["summary"]) == {"gp/cpg", "cma-cpg/cpg"}
    for run in result["runs"]:
        assert (run["world_seed"], run["training_worlds"]) == (run["seed"], 2)  # K worlds of the run's own seed
        assert run["episodes"] >= 10  # the budget is spent, at most one generation past it
        assert run["trace"] and all(a["episodes"] <= b["episodes"] for a, b in zip(run["trace"], run["trace"][1:]))
        assert run["best"]["episodes"] == 3 and run["trace"][-1]["walked"] == run["best"]["walked"]
        # 1 s held-out episodes end within a gait's stand (0.5 s) and ramp (2 strides): nothing walks in them,
        # so no run reaches walking and none succeeds (the hand-made traces below show the other outcomes)
        assert (run["best"]["walked"], run["episodes_to_walking"], run["success"]) == (0, None, False)
    assert (cpg["walked"], cpg["walks"]) == (0, False)
    for run in (r for r in result["runs"] if r["method"] == "cma-cpg"):
        # the peer's best scores what it scored in training on the K worlds of its seed, recomputed here
        task = make_task("flat", duration=0.75, posture=dict(baseline_spec().posture),
                         stride_duration=BASELINE.stride_duration, episodes=2, world_seed=run["seed"],
                         jump_weight=5.0)
        assert CPGFitness(task)(run["x"])[0] == run["training_fitness"]
        assert set(run["params"]) == {"crouch", "lean", "balance", "flexion", "flexion_phase", "compass",
                                      "compass_phase"}
    gp = [r for r in result["runs"] if r["method"] == "gp"]
    assert all(r["tuning_evaluations"] > 0 and r["formulas"] for r in gp)
    # the stored gait is the exact best: run again on the held-out worlds it validates as recorded
    vtask = validation_task(SearchBenchConfig(**TINY))
    for run in gp:
        spec = gait_from_dict(json.loads(json.dumps(run["gait"])))
        again = gait_validation([ValidationEpisode(vtask)((dict(spec.formulas), dict(spec.posture),
                                                           spec.stride_duration, k)) for k in range(3)])
        assert again == run["best"]
    table = search_markdown(result, "symgait bench search ...")
    assert "| gp | cpg |" in table and "| cma-cpg | cpg |" in table and "| CPG (hand-tuned) |" in table
    assert all(word in table for word in (f"`{CURRENT_SIM_MODEL}`", "K = 2", "N = 3", "validation seed 7"))


def test_the_bench_is_bit_identical_in_this_process(tiny):
    # seed 0 alone, in this process: its runs and the CPG's validation are the 2-worker bench's
    serial = bench_search(SearchBenchConfig(**(TINY | {"seeds": 1}), workers=0))

    def runs(result):
        return json.dumps([{k: v for k, v in r.items() if k != "seconds"} for r in result["runs"] if r["seed"] == 0])

    assert runs(serial) == runs(tiny) and serial["cpg"] == tiny["cpg"]
    assert serial["validation_worlds"] == tiny["validation_worlds"]


def _episode(walked, velocity, fell=False, cot=None):
    return {"walked": walked, "fell": fell, "velocity": velocity, "cost_of_transport": cot}


def test_a_gaits_cost_of_transport_is_the_median_of_the_worlds_it_walked():
    gait = gait_validation([_episode(True, 0.05, cot=c) for c in (2.0, 3.0, 5.0)]
                           + [_episode(False, 0.08, fell=True, cot=0.5), "lost"])
    assert gait["cost_of_transport"] == 3.0    # the fall's 0.5 and the lost episode do not count
    assert gait_validation([_episode(False, 0.0, fell=True, cot=1.0)])["cost_of_transport"] is None


def test_a_gait_walks_at_80_percent_of_the_worlds_and_its_velocity_counts_the_falls():
    four = gait_validation([_episode(True, 0.05)] * 4 + [_episode(False, 0.02, fell=True)])
    assert (four["walked"], four["walks"], four["falls"]) == (4, True, 1)
    assert four["mean_velocity"] == pytest.approx((4 * 0.05 + 0.02) / 5)  # the fall counts up to its fall
    assert four["interval"][0] < 0.8 < four["interval"][1] <= 1.0
    lost = gait_validation([_episode(True, 0.05)] * 3 + [_episode(False, 0.0, fell=True), "lost"])
    assert (lost["walked"], lost["walks"], lost["failed"]) == (3, False, 1)
    assert lost["mean_velocity"] == pytest.approx(3 * 0.05 / 5)


def test_episodes_to_walking_and_success_follow_the_best_gait_so_far():
    slow = gait_validation([_episode(True, 0.02)] * 5)
    fast = gait_validation([_episode(True, 0.06)] * 5)
    falls = gait_validation([_episode(False, 0.06, fell=True)] * 5)
    out = run_outcome([(9, None), (18, falls), (27, slow), (36, fast)], cpg_velocity=0.05)
    assert out["episodes_to_walking"] == 27 and out["success"] and out["best_velocity"] == 0.06
    out = run_outcome([(9, fast), (18, slow)], cpg_velocity=0.05)  # walks, but slower than the CPG
    assert out["episodes_to_walking"] == 9 and not out["success"]
    out = run_outcome([(9, falls)], cpg_velocity=0.01)  # fast but falling is no success
    assert out["episodes_to_walking"] is None and not out["success"]
    out = run_outcome([(9, slow), (18, falls)], cpg_velocity=0.01)  # walked once: the first stays, the end fails
    assert out["episodes_to_walking"] == 9 and not out["success"] and out["best"] is falls
    out = run_outcome([(9, fast), (18, None)], cpg_velocity=0.01)  # a last check skipped: no gait to judge
    assert out["episodes_to_walking"] == 9 and not out["success"] and out["best"]["episodes"] == 0
    four = gait_validation([_episode(True, 0.05)] * 4 + [_episode(False, 0.05, fell=True)])
    assert run_outcome([(5, four)], cpg_velocity=0.05)["success"]  # 4 of 5 worlds at the CPG's velocity
    assert not run_outcome([(5, four)], cpg_velocity=0.0501)["success"]
    assert run_outcome([], cpg_velocity=0.0) == {"best": gait_validation([]), "best_velocity": 0.0,
                                                  "episodes_to_walking": None, "success": False}


def test_every_method_is_scored_by_the_same_fitness():
    from symgait.evolution._settings import settings_from_preset
    from symgait.evolution.bench_search import cma_task

    config = SearchBenchConfig(**TINY)
    gp_task = settings_from_preset("flat", duration=config.duration, episodes=config.episodes, seed=1).task
    peer_task = cma_task(config, 1)
    same = ("duration", "episodes", "world_seed", "drift_weight", "energy_weight", "jump_weight", "fall_penalty",
            "early_fall_penalty", "aggregate", "slopes", "sim_model", "early_stop")
    assert {k: getattr(peer_task, k) for k in same} == {k: getattr(gp_task, k) for k in same}
    assert peer_task.jump_weight > 0


def test_cpg_params_keep_the_stride_duration():
    params = cpg_params([0.3, 0.0, 0.1, 0.1, 1.0, 0.1, 1.0])
    assert params.stride_duration == BASELINE.stride_duration and params.crouch == 0.3


@pytest.mark.parametrize("args, word", [(["--seeds", "0"], "--seeds"), (["--budget", "-1"], "--budget"),
                                        (["--methods", "gp,nope"], "--methods"),
                                        (["--screen", "20"], "--screen"), (["--episodes", "0"], "--episodes"),
                                        (["--validation-episodes", "0"], "--validation-episodes"),
                                        (["--validation-seed", "-1"], "--validation-seed"),
                                        # a bench this small would end in seconds were the seed let through
                                        (["--seeds", "3", "--validation-seed", "2", "--budget", "1", "--duration",
                                          "0.5", "--validation", "0.5", "--validation-episodes", "1", "--methods",
                                          "cma-cpg", "--starts", "cpg", "--workers", "0"], "--validation-seed"),
                                        (["--episodes", "two"], "--episodes")])
def test_bad_options_are_one_line_errors(args, word, capsys):
    assert main(["bench", "search", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and word in err


def test_json_output(tmp_path, capsys):
    code = main(["bench", "search", "--seeds", "1", "--budget", "2", "--duration", "1.5", "--episodes", "1",
                 "--validation", "1.5", "--validation-episodes", "2", "--methods", "cma-cpg", "--starts", "cpg",
                 "--workers", "0", "--json", "--out", str(tmp_path)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["summary"]["cma-cpg/cpg"]["seeds"] == 1 and "trace" not in data["runs"][0]
    assert data["config"]["validation_seed"] == 2000 and data["config"]["choice_seed"] == 1000
    assert len(data["validation_worlds"]) == 2
    readme = (tmp_path / "README.md").read_text()
    assert "--budget 2" in readme and "--episodes 1" in readme and "--validation-episodes 2" in readme
    assert f"--workers 0 --out {tmp_path}" in readme
    assert json.loads((tmp_path / "search.json").read_text())["runs"][0]["trace"]


def test_every_run_keeps_its_start_and_chooses_its_final_gait_on_worlds_of_the_choice_seed(tiny):
    from symgait.evolution._validate import choose_rank
    from symgait.evolution.bench_search import cma_task

    config = SearchBenchConfig(**TINY)
    for run in tiny["runs"]:
        rows = run["choice"]
        # the fittest in training and the start (the hand-tuned CPG here), each on M worlds of the choice seed
        assert 2 <= len(rows) <= config.choice_candidates + 1
        assert all(row["episodes"] == config.choice_episodes for row in rows)
        assert run["chosen_rank"] == choose_rank(rows)
        start = gait_from_dict(json.loads(json.dumps(run["gait"]))) if run["chosen_rank"] == len(rows) else None
        if start is not None:   # the run file keeps each constant to the digits it prints
            assert {k: str(v) for k, v in start.formulas.items()} == {
                k: str(v) for k, v in baseline_spec().formulas.items()}
    for run in (r for r in tiny["runs"] if r["method"] == "cma-cpg"):
        # the start was scored (its training fitness recomputed here) and stands among the candidates
        task = cma_task(config, run["seed"])
        assert run["start_x"] == [getattr(BASELINE, n) for n in run["params"]]
        assert run["choice"][-1]["training_fitness"] == CPGFitness(task)(run["start_x"])[0]


def test_the_peer_starts_from_its_start_and_steps_as_the_gp_tuner_within_its_own_budget():
    import numpy as np

    from symgait.evolution._search_peer import CPG_BOUNDS, run_cma

    config = SearchBenchConfig(**(TINY | {"duration": 0.25, "budget": 1, "cma_budget": 30}))
    asked = []

    def run_map(fn, items):  # the real fitness, each parameter vector noted as it is asked for
        asked.extend(items)
        return [fn(x) for x in items]

    trace, info = run_cma(config, 0, "cpg", run_map)
    start = np.array([getattr(BASELINE, n) for n in CPG_BOUNDS])
    assert asked[0] == start.tolist()                        # evaluated first, and kept in the trace
    assert trace[0][1].formulas == baseline_spec().formulas
    # the first generation's steps, per parameter, in units of the tuner's scale max(|c|, 0.1): sigma 0.2
    first = np.array(asked[1:10]) - start  # CMA-ES's population for 7 parameters: 4 + 3 ln 7, 9
    steps = np.abs(first) / np.maximum(np.abs(start), 0.1)
    assert 0.05 < float(np.median(steps)) < 0.4
    # the old rule (0.15 of each box) steps the phases by about 0.9 rad; the tuner's by 0.2 of 1.8 rad
    assert float(np.median(np.abs(first[:, list(CPG_BOUNDS).index("flexion_phase")]))) < 0.6
    assert 30 <= info["episodes"] < 30 + 13 * config.episodes  # its own budget, at most one generation past it

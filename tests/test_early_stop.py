"""Early termination of hopeless episodes: the episode runner's stop hook, the task's rule, its score
and what it saves (real DART, short episodes)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import sympy

from symgait.evolution import GaitFitness
from symgait.gp import Genome
from symgait.sim import Simulation, WorldConfig
from symgait.sim.bench import StandingController
from symgait.walking import (EarlyStop, FormulaController, WalkTask, baseline_controller, baseline_spec,
                             episode_score, gait_from_formulas, genome_from_gait, make_task)


@pytest.fixture(scope="module")
def sim():
    return Simulation(WorldConfig())


def test_a_standing_robot_is_stopped_once_the_rule_starts(sim):
    rule = EarlyStop(after=1.0)
    result = sim.run(StandingController(), 3.0, record=False, seed=3, stop=rule)
    assert result.stopped is not None and result.stopped.startswith("no forward progress")
    assert not result.fell and result.fall_time is None
    assert result.duration == pytest.approx(1.0, abs=0.008)  # the first control tick at or after 1 s
    whole = sim.run(StandingController(), 3.0, record=False, seed=3)
    assert whole.stopped is None and whole.duration == pytest.approx(3.0)


def test_the_rule_leaves_a_walking_episode_as_it_was(sim):
    stopped = sim.run(baseline_controller(), 6.0, record=True, seed=1, stop=EarlyStop())
    plain = sim.run(baseline_controller(), 6.0, record=True, seed=1)
    assert stopped.stopped is None and plain.distance > 0.06  # the CPG walks past the rule's bar
    assert stopped.distance == plain.distance
    assert np.array_equal(stopped.timeseries.to_numpy(), plain.timeseries.to_numpy(), equal_nan=True)


def test_the_corridor_stops_a_gait_that_leaves_the_line(sim):
    result = sim.run(baseline_controller(), 6.0, record=True, seed=1,
                     stop=EarlyStop(after=4.0, min_velocity=0.0, corridor=0.002))
    assert result.stopped is not None and result.stopped.startswith("left the corridor")
    side = result.timeseries["com_y"].to_numpy()
    judged = result.timeseries["t"].to_numpy()[:-1] >= 4.0  # the ticks the rule was asked at and let go
    assert abs(side[-1]) > 0.002 and (np.abs(side[:-1][judged]) <= 0.002).all()


def test_a_stop_is_scored_as_a_fall_at_its_time(sim):
    task = make_task("flat", duration=3.0, early_fall_penalty=1.0, early_stop=dict(after=1.0), criterion=None)
    stopped = sim.run(StandingController(), 3.0, record=False, seed=0, stop=task.early_stop)
    assert stopped.stopped
    lost = 1.0 - stopped.duration / task.duration
    expected = stopped.distance - task.drift_weight * abs(stopped.lateral_drift) - 1.0 - 1.0 * lost
    assert episode_score(stopped, task) == pytest.approx(expected)
    whole = sim.run(StandingController(), 3.0, record=False, seed=0)
    assert episode_score(whole, task) > episode_score(stopped, task) + 1.0  # standing whole costs no fall


def test_the_rule_is_saved_with_the_task_and_old_tasks_have_none():
    task = make_task("flat")
    assert task.early_stop == EarlyStop()
    data = json.loads(json.dumps(task.to_dict()))
    assert data["early_stop"] == {"after": 4.0, "min_velocity": 0.005, "corridor": 1.0}
    assert WalkTask.from_dict(data) == task
    del data["early_stop"]  # a task saved before the rule
    assert WalkTask.from_dict(data).early_stop is None
    assert make_task("flat", early_stop=None).early_stop is None


@pytest.mark.parametrize("bad", [dict(after=-1.0), dict(corridor=0.0), dict(min_velocity=float("nan")),
                                 dict(after=True), dict(speed=1.0)])
def test_bad_rules_are_refused_with_the_field_named(bad):
    with pytest.raises(ValueError, match="early_stop"):
        make_task("flat", early_stop=bad)


def test_the_fitness_counts_stops_and_the_seconds_simulated():
    task = make_task("flat", duration=5.0, posture=dict(baseline_spec().posture), stride_duration=1.543)
    cpg = genome_from_gait(task, baseline_spec())
    walker = Genome.from_formulas(cpg, task.evolved_dofs)
    stander = Genome.from_formulas({dof: sympy.Float(0.0) for dof in task.evolved_dofs}, task.evolved_dofs)
    fitness = GaitFitness(task)
    walk_fitness, walk = fitness(walker)
    stand_fitness, stand = fitness(stander)
    assert walk["stops"] == 0 and walk["simulated_seconds"] == pytest.approx(5.0) and walk["stopped"] is None
    assert stand["stops"] == 1 and stand["simulated_seconds"] == pytest.approx(4.0, abs=0.008)
    assert stand["stopped"].startswith("no forward progress") and walk_fitness > stand_fitness
    off = GaitFitness(make_task("flat", duration=5.0, posture=dict(baseline_spec().posture), early_stop=None))
    assert "stops" not in off(stander)[1]


def test_a_run_logs_what_the_rule_stopped_and_saves_the_rule(tmp_path):
    from symgait.evolution import EvaluatorOptions, load_run, settings_from_preset, start_run

    settings = settings_from_preset("quick", population=6, generations=2, duration=5.0, seed=1)
    assert settings.task.early_stop == EarlyStop() and settings.task.episodes == 3  # the quick preset
    start_run(settings, tmp_path / "on", options=EvaluatorOptions(workers=0))
    records = [json.loads(line) for line in (tmp_path / "on" / "history.jsonl").read_text().splitlines()]
    assert len(records) == 2
    for r in records:
        assert 0 <= r["stopped_episodes"] <= r["evaluations"]
        assert 0 < r["simulated_seconds"] <= r["planned_seconds"] == pytest.approx(5.0 * 3 * r["evaluations"])
    assert load_run(tmp_path / "on").settings.task.early_stop == EarlyStop()
    off = settings_from_preset("quick", population=6, generations=1, duration=5.0, seed=1, early_stop=False)
    start_run(off, tmp_path / "off", options=EvaluatorOptions(workers=0))
    record = json.loads((tmp_path / "off" / "history.jsonl").read_text().splitlines()[0])
    assert "stopped_episodes" not in record and load_run(tmp_path / "off").settings.task.early_stop is None


def test_the_cli_turns_the_rule_off_and_refuses_it_on_resume(tmp_path, capsys):
    from symgait.cli import main

    assert main(["evolve", "--resume", "--no-early-stop", "--run-dir", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "early-stop" in err and not (tmp_path / "x").exists()


# skip_after_fall: with K worlds per condition, none after a fall (or a stop) is run.

def _walker_and_stander(task):
    walker = Genome.from_formulas(genome_from_gait(task, baseline_spec()), task.evolved_dofs)
    stander = Genome.from_formulas({dof: sympy.Float(0.0) for dof in task.evolved_dofs}, task.evolved_dofs)
    return walker, stander


def test_after_a_stop_the_other_worlds_are_not_run_and_score_as_it():
    kwargs = dict(duration=5.0, posture=dict(baseline_spec().posture), episodes=3, world_seed=2)
    skipping, running = make_task("flat", skip_after_fall=True, **kwargs), make_task("flat", **kwargs)
    walker, stander = _walker_and_stander(skipping)
    fitness, metrics = GaitFitness(skipping)(stander)
    assert metrics["skipped"] == 2 and metrics["cost"] == 1.0 and metrics["stops"] == 1
    assert metrics["simulated_seconds"] == pytest.approx(4.0, abs=0.008) and metrics["planned_seconds"] == 15.0
    controller = FormulaController(gait_from_formulas(skipping, [stander[d] for d in skipping.evolved_dofs]))
    first = Simulation(WorldConfig()).run(controller, 5.0, record=False, seed=skipping.episode_seeds(0)[0],
                                          stop=skipping.early_stop)
    assert fitness == episode_score(first, skipping)   # the two worlds not run score as this one
    full_fitness, full = GaitFitness(running)(stander)
    assert full["cost"] == 3.0 and "skipped" not in full
    # A gait that walks every world is scored as before, all K run.
    assert GaitFitness(skipping)(walker)[0] == GaitFitness(running)(walker)[0]
    assert GaitFitness(skipping)(walker)[1]["skipped"] == 0


def test_the_quick_preset_skips_and_the_cli_turns_it_off_but_not_on_resume(tmp_path, capsys):
    from symgait.cli import main
    from symgait.evolution import settings_from_preset

    assert settings_from_preset("quick").task.skip_after_fall
    assert not settings_from_preset("quick", skip_after_fall=False).task.skip_after_fall
    assert not settings_from_preset("flat").task.skip_after_fall
    assert not settings_from_preset("quick", feedback=True).task.skip_after_fall   # open loop only
    assert settings_from_preset("quick", feedback=True, skip_after_fall=True).task.skip_after_fall
    data = make_task("flat", skip_after_fall=True).to_dict()
    assert WalkTask.from_dict(json.loads(json.dumps(data))).skip_after_fall
    del data["skip_after_fall"]   # a task saved before the rule ran every world
    assert not WalkTask.from_dict(data).skip_after_fall
    with pytest.raises(ValueError, match="skip_after_fall"):
        make_task("flat", skip_after_fall="yes")
    assert main(["evolve", "--resume", "--all-worlds", "--run-dir", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "all-worlds" in err and not (tmp_path / "x").exists()


# Seed 4's best at 30 generations before the quick preset charged for early falls (gait formulas, rad):
# it falls forward about 1.3 s in, having covered about 0.25 m (0.14 m on mx28-motor/4).
LUNGE = {"hip_roll": "-0.0475", "hip_pitch": "0.15*bell(2*phi + 1.39)",
         "knee": "0.15*pdiv(-0.351*pdiv(-0.351*cos(2*phi - 2.63), -0.00192), -0.00192)",
         "ankle_pitch": "0.6*sin(phi - 1.56)", "ankle_roll": "-0.518"}


def test_the_quick_preset_scores_a_forward_fall_below_standing_still():
    from symgait.evolution import settings_from_preset
    from symgait.serialize import text_to_expr
    from symgait.walking import GaitSpec

    def fitness(task, formulas):
        spec = GaitSpec(formulas={d: text_to_expr(f, ["phi"]) for d, f in formulas.items()},
                        posture=dict(task.posture), stride_duration=task.stride_duration)
        score, metrics = GaitFitness(task)(genome_from_gait(task, spec))
        return score, metrics

    quick = settings_from_preset("quick").task
    assert quick.early_fall_penalty == 2.0
    assert settings_from_preset("quick", feedback=True).task.early_fall_penalty == 0.0  # open loop only
    assert settings_from_preset("quick", early_fall_penalty=0.5).task.early_fall_penalty == 0.5
    assert settings_from_preset("flat").task.early_fall_penalty == 0.0
    lunge, lunge_metrics = fitness(quick, LUNGE)
    stand, stand_metrics = fitness(quick, {})
    assert lunge_metrics["fell"] and lunge_metrics["distance"] > 0.1 and stand_metrics["stopped"]
    assert lunge < stand   # surviving longer is worth more than the metres a fall covers
    # The trap the penalty removes: up to mx28-motor/3 the lunge outscored standing still without it; on
    # mx28-motor/4 it covers 0.14 m and no longer does, but the penalty still costs the early fall more.
    old = settings_from_preset("quick", early_fall_penalty=0.0).task
    assert old.early_fall_penalty == 0.0
    assert fitness(old, LUNGE)[0] - lunge > fitness(old, {})[0] - stand + 0.2

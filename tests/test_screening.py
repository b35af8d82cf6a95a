"""Multi-fidelity screening, the episode budget and their run files (real DART, short episodes)."""

from __future__ import annotations

import json

import pytest
import sympy

from symgait.evolution import GaitFitness, SettingsError, settings_from_preset
from symgait.evolution._screening import ScreenConfig, ScreenedMap, screen_task
from symgait.gp import Genome, SafeTask
from symgait.walking import baseline_spec, genome_from_gait, make_task

PHI = sympy.Symbol("phi", real=True)


def _genomes(task):
    cpg = genome_from_gait(task, baseline_spec())
    walker = Genome.from_formulas(cpg, task.evolved_dofs)
    # a knee that folds the leg at once: the robot drops within a second or two
    faller = Genome.from_formulas({**cpg, "knee": sympy.Float(-8.0) + 0 * PHI}, task.evolved_dofs)
    return walker, faller


def test_screen_task_keeps_one_condition_and_a_short_episode():
    task = make_task("slope", duration=6.0)
    cut = screen_task(task, ScreenConfig(duration=2.0, condition=2))
    assert cut.slopes == (6.0,) and cut.course is None and cut.duration == 2.0
    with pytest.raises(ValueError, match="shorter"):
        screen_task(task, ScreenConfig(duration=6.0))
    with pytest.raises(ValueError, match="conditions"):
        screen_task(task, ScreenConfig(duration=2.0, condition=3))
    with pytest.raises(ValueError, match="positive"):
        ScreenConfig(duration=0)


def test_a_genome_that_falls_in_the_screen_is_not_run_in_full():
    task = make_task("flat", duration=5.0, posture=dict(baseline_spec().posture), stride_duration=1.543)
    walker, faller = _genomes(task)
    calls = []

    def serial(fn, items):
        items = list(items)
        calls.append((fn, len(items)))
        return [fn(g) for g in items]

    screened = ScreenedMap(serial, task, ScreenConfig(duration=2.5))
    full_fn = SafeTask(GaitFitness(task))
    out = screened(full_fn, [walker, faller])
    assert [n for _, n in calls] == [2, 1] and calls[1][0] is full_fn  # only the walker ran in full
    walk, fall = out
    assert walk.metrics["fidelity"] == "full" and fall.metrics["fidelity"] == "screen"
    assert fall.metrics["fell"] and walk.fitness > fall.fitness
    assert walk.metrics["cost"] == pytest.approx(1.5) and fall.metrics["cost"] == pytest.approx(0.5)
    assert walk.fitness == full_fn(walker).fitness  # the full score is the task's, unchanged
    assert screened.last["screened"] == 2 and screened.last["promoted"] == 1
    assert screened.last["screen_episodes"] == pytest.approx(1.0)


def test_a_run_with_screen_tuning_and_budget_logs_and_resumes_bit_identically(tmp_path):
    from symgait.evolution import load_run, resume_run, start_run

    settings = settings_from_preset("quick", population=6, duration=3.0, budget=14, screen=1.5, tune=True, episodes=1,
                                    seed=2, seed_gait="baseline")
    assert settings.generations > 1000  # the budget ends the run
    straight = start_run(settings, tmp_path / "a", options=_serial())
    records = [json.loads(line) for line in (tmp_path / "a" / "history.jsonl").read_text().splitlines()]
    assert records[-1]["episodes_total"] >= 14 > records[-2]["episodes_total"]
    assert all(r["budget"] == 14 and r["screened"] >= r["promoted"] for r in records)
    assert sum(r["tuning_evaluations"] for r in records) > 0
    assert all(e.metrics.get("fidelity") == "full" for e in straight.engine.hall_of_fame)
    saved = json.loads((tmp_path / "a" / "run.json").read_text())["settings"]
    assert saved["budget"] == 14 and saved["screen"]["duration"] == 1.5 and saved["tuning"]["iterations"] >= 1

    # a run with a smaller budget, extended on resume, is the run started with the larger one
    cut = settings_from_preset("quick", population=6, duration=3.0, budget=6, screen=1.5, tune=True, seed=2, episodes=1,
                               seed_gait="baseline")
    spent = start_run(cut, tmp_path / "b", options=_serial()).engine.cost
    with pytest.raises(SettingsError, match="less than the"):
        resume_run(tmp_path / "b", options=_serial(), budget=spent - 1)
    resumed = resume_run(tmp_path / "b", options=_serial(), budget=14)
    extension, = json.loads((tmp_path / "b" / "run.json").read_text())["extensions"]
    assert extension["budget"] == 6 and extension["at_episodes"] == spent
    assert resumed.engine.generation == straight.engine.generation
    strip = lambda s: {k: v for k, v in s.items() if k != "history"}  # noqa: E731 - timings differ
    assert strip(resumed.engine.to_state()) == strip(straight.engine.to_state())
    assert load_run(tmp_path / "b").engine.tuner is not None


def _serial():
    from symgait.evolution import EvaluatorOptions

    return EvaluatorOptions(workers=0)


def test_cli_budget_errors_are_one_line(tmp_path, capsys):
    from symgait.cli import main

    for value in ("-3", "0", "inf"):
        assert main(["evolve", "--budget", value, "--run-dir", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--budget" in err
    assert not (tmp_path / "x").exists()


def test_the_screen_runs_one_world_whatever_the_tasks_k():
    task = make_task("flat", duration=6.0, episodes=3)
    cut = screen_task(task, ScreenConfig(duration=2.0))
    assert cut.episodes == 1 and cut.episode_seeds(0) == task.episode_seeds(0)[:1]

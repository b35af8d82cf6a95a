"""One contract for every registered walking task (dm_control style), and the episode score's rules."""

import math
from dataclasses import replace
from types import SimpleNamespace

import pytest

from symgait.cpg import baseline_spec
from symgait.evolution import EPISODE_METRICS, GaitFitness
from symgait.gait import INPUT_SYMBOLS
from symgait.gp import Genome
from symgait.walking import (FALL_PENALTY, INVALID_SCORE, TASKS, WalkTask, episode_score, gait_from_formulas,
                             make_task)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_task_honours_the_contract(name):
    task = replace(TASKS[name], duration=1.0)
    assert WalkTask.from_dict(task.to_dict()) == task
    assert "fitness" in task.to_dict()["fitness_formula"]
    configs = task.world_configs()
    assert len(configs) == task.n_conditions >= 1
    spec = baseline_spec()
    genome = Genome.from_formulas({d: spec.formula(d) / task.amplitude for d in task.evolved_dofs},
                                  task.evolved_dofs)
    fitness, metrics = GaitFitness(task)(genome)
    assert math.isfinite(fitness) and fitness > INVALID_SCORE
    assert set(EPISODE_METRICS) <= set(metrics)
    # the genome's expressions are in units of the task's amplitude
    gait = gait_from_formulas(task, [genome[d] for d in task.evolved_dofs])
    phi = INPUT_SYMBOLS[0]
    assert float(gait.formula("knee").subs(phi, 1.747)) == pytest.approx(float(spec.formula("knee").subs(phi, 1.747)))


def _episode(**kw):
    base = dict(invalid=None, distance=0.5, lateral_drift=0.1, fell=False, fall_time=None, duration=10.0,
                cost_of_transport=1.0)
    return SimpleNamespace(**{**base, **kw})


def test_score_rewards_distance_and_penalises_drift_falls_and_invalid_episodes():
    assert episode_score(_episode(), drift_weight=0.5) == pytest.approx(0.45)
    early = episode_score(_episode(fell=True, fall_time=2.0), drift_weight=0.5)
    late = episode_score(_episode(fell=True, fall_time=9.0), drift_weight=0.5)
    assert early < late < 0.45 - FALL_PENALTY
    assert episode_score(_episode(invalid="NaN target"), drift_weight=0.5) == INVALID_SCORE
    # a lunge that covers a metre and falls never beats standing still
    assert episode_score(_episode(distance=1.0, lateral_drift=0.0, fell=True, fall_time=9.9),
                         drift_weight=0.5) < episode_score(_episode(distance=0.0, lateral_drift=0.0),
                                                           drift_weight=0.5)


@pytest.mark.parametrize("overrides, message", [
    ({"duration": -1.0}, "duration"), ({"stride_duration": 0.0}, "stride duration"),
    ({"slopes": (45.0,)}, "slopes"), ({"evolved_dofs": ("elbow",)}, "unknown leg DOF"),
    ({"amplitude": 0.0}, "amplitude"),
])
def test_bad_task_settings_say_what_to_fix(overrides, message):
    with pytest.raises(ValueError, match=message):
        make_task("flat", **overrides)


def test_a_slope_replaces_the_course_of_the_course_preset():
    from symgait.evolution import settings_from_preset

    task = settings_from_preset("course", slope=5.0).task
    assert task.course is None and task.slopes == (5.0,) and task.n_conditions == 1

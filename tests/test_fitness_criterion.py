"""The walking gate of the fitness: a gait that does not step at the task's stride time with its heading
kept never outranks one that does (symgait.walking._task)."""

import math
from dataclasses import replace
from types import SimpleNamespace

import pytest

from symgait.evolution import GaitFitness, settings_from_preset
from symgait.gp import Genome
from symgait.walking import (FITNESS_FORMULA, SCORE_BAND, WALK_GAP, WALKING, WalkTask, baseline_spec, condition_score,
                             episode_score, genome_from_gait, judge, make_task, task_fitness, walks_for_fitness)

TASK = WalkTask(name="t", duration=10.0)


def _episode(**kw):
    """A walking episode at the task's stride time; keywords change it."""
    base = dict(invalid=None, distance=0.2, velocity=0.02, lateral_drift=0.01, heading_change=0.0, heading_drift=0.01,
                fell=False, fall_time=None, stopped=None, duration=10.0, cost_of_transport=1.0, jump_fraction=0.0,
                step_count=12, swing_clearance=0.02, duty_factor=0.6, alternation=1.0,
                stride_duration=TASK.stride_duration)
    return SimpleNamespace(**{**base, **kw})


WALKER = _episode()
NOT_WALKING = {
    "shuffle": _episode(distance=3.0, velocity=0.3, swing_clearance=0.002),
    "flat-footed": _episode(distance=3.0, velocity=0.3, duty_factor=0.97),
    "no alternation": _episode(distance=3.0, velocity=0.3, alternation=0.3),
    "three steps a stride": _episode(distance=3.0, velocity=0.3, stride_duration=TASK.stride_duration / 3),
    # turned by 30 degrees, though its CoM went straight: the criterion's drift escape passes it, the gate not
    "turns": _episode(distance=3.0, velocity=0.3, heading_change=math.radians(30.0), heading_drift=0.0),
    "fell far": _episode(distance=3.0, velocity=0.3, fell=True, fall_time=9.0),
}


def test_the_walker_walks_by_the_one_criterion_and_each_other_fails_one_of_its_checks():
    assert judge(WALKER, WALKING, stride_duration=TASK.stride_duration).walks and walks_for_fitness(WALKER, TASK)
    for name, episode in NOT_WALKING.items():
        assert not walks_for_fitness(episode, TASK), name
    assert judge(NOT_WALKING["turns"], WALKING, stride_duration=TASK.stride_duration).walks


@pytest.mark.parametrize("name", sorted(NOT_WALKING))
@pytest.mark.parametrize("aggregate", ["mean", "min"])
def test_a_gait_that_does_not_walk_never_outranks_a_slow_walker(name, aggregate):
    task = replace(TASK, aggregate=aggregate, episodes=3, jump_weight=5.0)
    # the walker at its worst (chattering, backwards within the band), the other at its best
    slow = _episode(distance=-2.0, jump_fraction=1.0)
    assert walks_for_fitness(slow, task)
    walker = task_fitness([condition_score([slow] * 3, task)] * 2, task)
    other = task_fitness([condition_score([NOT_WALKING[name]] * 3, task)] * 2, task)
    assert other < -SCORE_BAND - WALK_GAP < -SCORE_BAND <= walker
    # without the gate (a task saved before it) the distance decides, and the other ranks first
    plain = replace(task, criterion=None)
    assert condition_score([NOT_WALKING[name]] * 3, plain) > condition_score([slow] * 3, plain)


def test_below_the_gate_a_gait_closer_to_stepping_ranks_higher():
    # the same shuffle, with a lower and a higher swing: the higher misses the clearance by less
    low = _episode(swing_clearance=0.001, duty_factor=0.95)
    higher = _episode(swing_clearance=0.008, duty_factor=0.95)
    assert episode_score(low, TASK) < episode_score(higher, TASK) < -SCORE_BAND - WALK_GAP
    # and a stand without any stepping figure below a fall-free shuffle
    stand = _episode(distance=0.0, step_count=0, swing_clearance=None, duty_factor=None, alternation=None,
                     stride_duration=None)
    assert episode_score(stand, TASK) < episode_score(low, TASK)


def test_new_tasks_gate_on_the_criterion_and_old_task_dicts_score_as_they_were_scored():
    task = settings_from_preset("quick").task
    assert task.criterion == WALKING
    saved = task.to_dict()
    assert saved["criterion"] == WALKING.to_dict() and "walking criterion" in saved["fitness_formula"]
    assert WalkTask.from_dict(saved) == task
    del saved["criterion"]  # a run saved before the gate
    old = WalkTask.from_dict(saved)
    assert old.criterion is None
    shuffle = NOT_WALKING["shuffle"]
    assert episode_score(shuffle, old) == pytest.approx(3.0 - 0.5 * 0.01)
    with pytest.raises(ValueError, match="criterion must be null"):
        make_task("flat", criterion={"min_swing_clearance": 0.01, "wings": 2})
    assert str(SCORE_BAND) in FITNESS_FORMULA or f"{SCORE_BAND:g}" in FITNESS_FORMULA


def test_the_hand_tuned_cpg_shuffles_on_this_model_and_scores_below_the_gate():
    # The CPG keeps its soles on the ground (duty factor 0.97 on mx28-motor/2): real DART, one short episode.
    task = make_task("flat", duration=4.0, posture=dict(baseline_spec().posture), early_stop=None)
    genome = Genome.from_formulas(genome_from_gait(task, baseline_spec()), task.evolved_dofs)
    fitness, metrics = GaitFitness(task)(genome)
    assert metrics["walked"] == 0
    assert fitness < -SCORE_BAND - WALK_GAP
    plain, _ = GaitFitness(replace(task, criterion=None))(genome)
    assert fitness <= min(max(plain, -SCORE_BAND), SCORE_BAND) - 2 * SCORE_BAND - WALK_GAP


def test_a_heading_horizon_gives_a_short_episode_its_share_of_the_heading_limit():
    # 12 s with a 30 s horizon: 8 deg. A gait turning 10 deg in 12 s (25 deg in 30 s) walks by the whole limit
    # and not by its share; 6 deg passes both; below the gate the miss is measured against the share.
    task = WalkTask(name="t", duration=12.0)
    horizon = replace(task, heading_horizon=30.0)
    assert task.heading_limit() == WALKING.max_heading_change
    assert horizon.heading_limit() == pytest.approx(WALKING.max_heading_change * 12.0 / 30.0)
    turning = _episode(heading_change=math.radians(10.0), duration=12.0)
    straight = _episode(heading_change=math.radians(-6.0), duration=12.0)
    assert walks_for_fitness(turning, task) and not walks_for_fitness(turning, horizon)
    assert walks_for_fitness(straight, task) and walks_for_fitness(straight, horizon)
    more = _episode(heading_change=math.radians(14.0), duration=12.0)
    assert episode_score(more, horizon) < episode_score(turning, horizon) < -SCORE_BAND - WALK_GAP
    # an episode longer than the horizon gets the whole limit, no more
    assert replace(horizon, duration=60.0).heading_limit() == WALKING.max_heading_change


def test_the_heading_horizon_is_saved_and_tasks_saved_before_it_load_without_one():
    task = settings_from_preset("quick", heading_horizon=30.0).task
    assert task.heading_horizon == 30.0
    assert WalkTask.from_dict(task.to_dict()) == task
    saved = task.to_dict()
    del saved["heading_horizon"]
    assert WalkTask.from_dict(saved).heading_horizon is None
    # the quick preset judges the heading per 30 s; 0 turns it off; the other presets have none
    assert settings_from_preset("quick").task.heading_horizon == 30.0
    assert settings_from_preset("quick", heading_horizon=0).task.heading_horizon is None
    assert settings_from_preset("flat").task.heading_horizon is None
    for bad in (-5.0, float("nan"), True):
        with pytest.raises(ValueError, match="--heading-horizon"):
            settings_from_preset("quick", heading_horizon=bad)
    for bad in (0, -5.0, float("inf"), True, "30"):  # a task has a horizon or none, never 0
        with pytest.raises(ValueError, match="heading_horizon"):
            WalkTask(name="t", heading_horizon=bad)

"""Training worlds with terrain and disturbances: a slope drawn per episode, pushes, the model's ranges."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symgait.evolution import GaitFitness, settings_from_preset
from symgait.evolution._screening import ScreenConfig, screen_task
from symgait.gp import Genome
from symgait.sim import Physics, Randomization, Simulation, WorldConfig, episode_seed
from symgait.sim._randomize import draw_world
from symgait.sim.bench import StandingController
from symgait.walking import TASKS, WalkTask, baseline_spec, make_task

ROOT = Path(__file__).resolve().parents[1]
NEW_FIELDS = ("slope_range", "pushes", "push_directions", "push_duration", "world_ranges")


def _drawn_slopes(task, condition, episodes):
    config = task.world_configs()[condition]
    return [Physics(config, seed).draw.slope_deg for seed in task.episode_seeds(condition)[:episodes]]


def test_each_episode_draws_its_slope_in_the_range_from_its_seed():
    task = make_task("flat", slopes=(), slope_range=(-10.0, 10.0), episodes=6, world_seed=3)
    assert task.n_conditions == 1
    slopes = _drawn_slopes(task, 0, 6)
    assert all(-10.0 <= s <= 10.0 for s in slopes)
    assert len(set(slopes)) == 6
    assert _drawn_slopes(task, 0, 6) == slopes  # the same seeds, the same worlds
    other = make_task("flat", slopes=(), slope_range=(-10.0, 10.0), episodes=6, world_seed=4)
    assert _drawn_slopes(other, 0, 6) != slopes
    # the world is built on the drawn slope (the robot starts on it)
    physics = Physics(task.world_configs()[0], task.episode_seeds(0)[1])
    assert physics.terrain.slope_at(0.5) == pytest.approx(math.radians(slopes[1]))
    assert physics.config.slope_deg == slopes[1]


def test_a_slope_range_is_one_more_condition_after_the_fixed_ones():
    task = make_task("slope", slope_range=(2.0, 4.0))
    configs = task.world_configs()
    assert [c.slope_deg for c in configs] == [-6.0, 0.0, 6.0, 0.0]
    assert [c.randomization.slope_range for c in configs] == [None, None, None, (2.0, 4.0)]
    assert task.condition_names()[-1] == "slopes drawn in [+2, +4] deg"
    # the fixed conditions meet the worlds they met without the range
    assert configs[:3] == TASKS["slope"].world_configs()


@pytest.mark.parametrize("condition, ground", [(0, (0.0,)), (1, "updown"), (2, (-3.0, 3.0))])
def test_a_screen_of_a_task_with_a_slope_range_runs_its_one_condition(condition, ground):
    task = make_task("course", slopes=(0.0,), slope_range=(-3.0, 3.0), duration=20.0)
    screen = screen_task(task, ScreenConfig(duration=2.0, condition=condition))
    assert screen.n_conditions == 1 and screen.episodes == 1
    assert ground in (screen.slopes, screen.course, screen.slope_range)


def _com(result):
    return result.timeseries[["t", "com_x", "com_y"]].to_numpy()


def test_a_push_of_the_given_force_changes_the_com_velocity():
    push = Randomization(posture=0.0, push_force=20.0, push_directions="axes", push_window=(1.0, 1.0))
    sim = Simulation(WorldConfig(randomization=push))
    result = sim.run(StandingController(), 1.6, seed=5)
    draw = sim.physics.draw
    assert draw.push_time == 1.0 and np.linalg.norm(draw.push) == pytest.approx(20.0)
    assert sorted(np.abs(draw.push[:2])) == [0.0, 20.0]  # one of front, back, left, right
    com = _com(result)
    direction = draw.push[:2] / 20.0

    def velocity(t0, t1):
        i, j = np.searchsorted(com[:, 0], [t0, t1])
        return float((com[j, 1:] - com[i, 1:]) @ direction / (com[j, 0] - com[i, 0]))

    before, after = velocity(0.8, 0.96), velocity(1.1, 1.26)
    assert abs(before) < 0.02
    # 20 N for 0.1 s on a 2.9 kg robot is up to 0.7 m/s; the soles' friction takes some of it
    assert after > 0.1


def test_pushes_draw_one_of_their_magnitudes_and_directions():
    forces = set()
    for seed in range(40):
        draw = draw_world(np.random.default_rng(seed), Randomization(push_force=(5.0, 10.0), push_directions="axes"),
                          n_bodies=3, n_joints=2)
        forces.add(round(float(np.linalg.norm(draw.push)), 9))
        assert 2.0 <= draw.push_time <= 8.0
    assert forces == {5.0, 10.0}


def test_a_push_from_one_side_points_away_from_it_in_the_same_worlds_as_the_others():
    expected = {"from-front": (-1.0, 0.0), "from-back": (1.0, 0.0), "from-left": (0.0, -1.0), "from-right": (0.0, 1.0)}
    for seed in range(12):
        draws = {side: draw_world(np.random.default_rng(seed), Randomization(push_force=10.0, push_directions=side,
                                                                             slope_range=(-10.0, 10.0)),
                                  n_bodies=3, n_joints=2) for side in ("axes", *expected)}
        for side, (x, y) in expected.items():
            assert tuple(draws[side].push[:2] / 10.0) == (x, y)
            # only the direction differs: the instant, the friction and the slope are the axes draw's
            assert (draws[side].push_time, draws[side].friction_scale, draws[side].slope_deg) == (
                draws["axes"].push_time, draws["axes"].friction_scale, draws["axes"].slope_deg)


def test_a_task_pushes_within_its_episodes():
    task = make_task("flat", pushes=(10.0,), duration=12.0)
    randomization = task.world_configs()[0].randomization
    assert randomization.push_force == 10.0 and randomization.push_duration == 0.1
    start, end = randomization.push_window
    assert 0 < start < end and end + randomization.push_duration < task.duration
    longer = make_task("flat", pushes=(10.0,), duration=30.0).world_configs()[0].randomization
    assert longer.push_window[1] > end  # a 30 s validation world is pushed anywhere in its 30 s


def test_a_world_without_slope_or_push_draws_what_it_drew_before():
    # figures of draw_world(default_rng(4), Randomization(push_force=15), 3 bodies, 2 joints) at commit 6a162f9
    rng = np.random.default_rng(4)
    draw = draw_world(rng, Randomization(push_force=15.0), n_bodies=3, n_joints=2)
    assert draw.friction_scale == 1.177222442228947
    assert draw.push_time == 5.653109701067286
    assert draw.push.tolist() == [-4.19710635467593, -14.400843664436431, 0.0]
    assert rng.uniform() == 0.9428036791291672  # the sensors' biases come next, as before
    assert draw.slope_deg is None


@pytest.mark.parametrize("name", sorted(TASKS))
def test_old_task_dicts_load_as_the_task_they_were(name):
    task = TASKS[name]
    old = {k: v for k, v in task.to_dict().items() if k not in NEW_FIELDS}
    loaded = WalkTask.from_dict(json.loads(json.dumps(old)))
    assert loaded == task and loaded.world_configs() == task.world_configs()
    assert loaded.world_configs()[0].randomization == Randomization()


def test_a_committed_run_loads_with_the_worlds_it_trained_on():
    path = ROOT / "results/archive/mx28-motor-1/main_command/restart_runs_598ab58/rs-s0/run.json"
    data = json.loads(path.read_text())
    task = WalkTask.from_dict(data["settings"]["task"] if "settings" in data else data["task"])
    assert task.slope_range is None and task.pushes == () and task.world_ranges == {}
    assert all(c.randomization.slope_range is None and not c.randomization.push_forces for c in task.world_configs())


def test_terrain_and_pushes_are_saved_with_the_run_and_scored_alike():
    settings = settings_from_preset("quick", slope_range=(-8.0, 8.0), pushes=(5.0, 10.0), push_directions="axes",
                                    world_ranges={"friction": 0.3}, duration=1.0, episodes=2)
    task = settings.task
    assert task.slopes == () and task.course is None and task.n_conditions == 1
    again = WalkTask.from_dict(json.loads(json.dumps(task.to_dict())))
    assert again == task and again.world_configs() == task.world_configs()
    assert task.world_configs()[0].randomization.friction == 0.3
    spec = baseline_spec()
    genome = Genome.from_formulas({d: spec.formula(d) / task.amplitude for d in task.evolved_dofs},
                                  task.evolved_dofs)
    first = GaitFitness(task)(genome)
    assert GaitFitness(again)(genome) == first


@pytest.mark.parametrize("bad", [
    dict(slope_range=(5.0, -5.0)), dict(slope_range=(0.0, 40.0)), dict(pushes=(0.0,)),
    dict(push_directions="up"), dict(pushes=(5.0,), push_duration=0.0), dict(world_ranges={"gravity": 0.1}),
    dict(world_ranges={"mass": 2.0}), dict(pushes=(5.0,), sim_model="velocity-servo/0"),
])
def test_bad_terrain_and_pushes_raise(bad):
    with pytest.raises(ValueError):
        make_task("flat", **bad)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "symgait.cli", *args], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


@pytest.mark.parametrize("command", ["evolve", "simulate", "validate"])
@pytest.mark.parametrize("option, value, fix", [
    ("--slopes", "10:-10", "LOW <= HIGH"), ("--slopes", "ten", "e.g. -10:10"), ("--slopes", "-40:0", "within"),
    ("--pushes", "10X", "e.g. 10N"), ("--pushes", "5N,-5N", "e.g. 10N"), ("--vary", "friction", "NAME=RANGE"),
])
def test_bad_slopes_or_pushes_exit_2_with_one_line_and_the_fix(tmp_path, command, option, value, fix):
    out = tmp_path / "out"
    where = {"evolve": ["--run-dir", str(out)], "simulate": ["--out", str(out)], "validate": [str(tmp_path)]}
    proc = _cli(command, *where[command], option, value)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and option in lines[0] and fix in lines[0], proc.stderr
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--resume", "--slopes", "-5:5"], "drop --slopes"),
    (["--resume", "--pushes", "5N", "--vary", "mass=0.1"], "drop --pushes, --vary"),
    (["--vary", "mass=2"], "--vary: Randomization.mass=2.0 is a relative range: use 0 <= value < 1"),
    (["--vary", "gravity=1"], "--vary: unknown randomisation range 'gravity'; choose from friction"),
    (["--push-duration", "0.2"], "give --pushes FORCE too"),
    (["--pushes", "5N", "--push-duration", "7"], "--push-duration: a push lasts more than 0 s and at most half"),
])
def test_evolve_names_the_option_of_bad_terrain_and_pushes(tmp_path, args, message):
    proc = _cli("evolve", "--run-dir", str(tmp_path / "run"), *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not (tmp_path / "run").exists()


def test_simulate_rates_a_gait_on_drawn_slopes_and_pushes(tmp_path):
    options = ["--slopes", "-10:10", "--pushes", "5N", "--push-directions", "axes"]
    proc = _cli("simulate", "--episodes", "2", "--duration", "2.5", *options, "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert "on slopes drawn in [-10, +10] degrees, pushed by 5 N" in proc.stdout
    proc = _cli("simulate", "--episodes", "2", "--duration", "2.5", *options, "--out", str(tmp_path / "out"), "--json")
    episodes = json.loads(proc.stdout)["per_episode"]
    # the worlds a task with the same options draws, from the same seeds
    task = make_task("flat", slopes=(), slope_range=(-10.0, 10.0), pushes=(5.0,), push_directions="axes",
                     duration=2.5, episodes=2, world_seed=2000)
    config = task.world_configs()[0]
    for seed, episode in zip(task.episode_seeds(0), episodes):
        draw = Physics(config, seed).draw
        assert int(episode["seed"]) == seed
        assert episode["slope_deg"] == draw.slope_deg and -10 <= draw.slope_deg <= 10
        assert episode["push"] == [draw.push_time, *draw.push[:2].tolist()]
    assert episodes[0]["slope_deg"] != episodes[1]["slope_deg"]

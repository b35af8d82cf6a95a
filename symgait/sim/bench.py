"""``bench sim``: the cost of an episode, and of its physics step against a bare ``world.step()``.

Two measurements, each made in one run so that load from other processes falls on both sides:

* The step: the episode runs as an evaluation runs it (``record=False``: world build, placement, the
  servo law and the energy integral every physics step, the sensors the controller reads, checks and
  the controller at the control rate, metrics), except that each ``world.step()`` call is also timed
  on its own. So, on the same model, the same number of steps and the very same physics:

  - bare_step_us: mean wall time of ``world.step()`` alone;
  - episode_step_us: wall time of the whole episode divided by its physics steps (the two clock
    reads per step are counted in it);
  - ratio = episode_step_us / bare_step_us: what Python around the physics costs;
  - realtime_factor: simulated seconds per wall-clock second of the episode;
  - ratio_recorded (and episode_step_us_recorded): the same for a recorded episode (``record=True``:
    every sensor group, whatever the controller reads, and the time series), alternating.

* The old model (with ``old_controller``): the same step measurement on ``WorldConfig.legacy()``,
  alternating with the current one: velocity_servo_episode_step_us, and cost_vs_velocity_servo, the
  current model's wall time per simulated second over the old one's.

* The episode: a whole ``episode_duration`` episode (10 s) without records, as an evaluation runs
  it, at the default fidelity and at the reference one (``WorldConfig.fidelity``: every collision box
  and the numpy servo law, the settings before issue 14; the same results bit for bit), alternating:

  - episodes_per_core_hour: 3600 / the median CPU seconds of one episode at the default fidelity;
  - episodes_per_core_hour_reference: the same at the reference fidelity;
  - fidelity_speedup: their ratio (what the default fidelity buys);
  - step_us / step_us_reference: CPU time per physics step of those episodes.

CPU time (``time.process_time``) rather than wall time, so that waiting for a shared core is not
counted; contention still slows a process that runs (caches), which is why the two sides alternate.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from symgait.robot import N_JOINTS, joint_index

from ._episode import Simulation, _check_controller
from ._world import ConfigError, WorldConfig

__all__ = ["bench_sim", "StandingController"]


class StandingController:
    """Holds a crouch (hip pitch -a, knee 2a, ankle pitch -a, anatomical): both soles stay flat."""

    def __init__(self, crouch: float = 0.4):
        q = np.zeros(N_JOINTS)
        # Model signs of the anatomical leg angles (as symgait.robot.anatomical_sign gives them),
        # written out so the simulation does not depend on the gait module.
        for side, hip, knee, ankle in (("l", -1, -1, 1), ("r", 1, 1, -1)):
            q[joint_index(f"j_thigh2_{side}")] = hip * -crouch
            q[joint_index(f"j_tibia_{side}")] = knee * 2 * crouch
            q[joint_index(f"j_ankle1_{side}")] = ankle * -crouch
        self.targets = q

    def reset(self) -> None:
        pass

    def step(self, t, observation):
        return self.targets


def _run(config: WorldConfig, controller, duration: float, *, record: bool, timed: bool):
    """(result, seconds inside world.step()) of one episode in a fresh Simulation."""
    bare = [0.0]

    def hook(step):
        clock = time.perf_counter

        def timed_step():
            start = clock()
            step()
            bare[0] += clock() - start
        return timed_step

    result = Simulation(config).run(controller, duration, record=record, step_hook=hook if timed else None)
    return result, bare[0]


def _step_cost(config: WorldConfig, controller, steps: int, record: bool = False):
    start = time.perf_counter()
    result, bare = _run(config, controller, steps * config.time_step, record=record, timed=True)
    wall = time.perf_counter() - start
    done = max(1, round(result.duration / config.time_step))
    return wall / done, bare / done, result


def _episode_cpu(config: WorldConfig, controller, duration: float):
    start = time.process_time()
    result, _ = _run(config, controller, duration, record=False, timed=False)
    return time.process_time() - start, result


def _check_int(name, value, low):
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{name}={value!r}: use an integer >= {low}")


def bench_sim(*, steps: int = 4000, repeats: int = 3, controller=None, config: WorldConfig | None = None,
              episode_duration: float = 10.0, old_controller=None) -> dict:
    """Measure an episode step and an episode's cost (see the module docstring for the keys).

    controller: default a standing crouch; pass e.g. the baseline CPG to measure a walking episode.
    config: the world (default ``WorldConfig()``); the reference side is it with fidelity="reference".
    old_controller: with one, the step is also measured on the model before the MX-28 rewrite
    (``WorldConfig.legacy()``: velocity servos, ideal sensors, no latency), alternating with the
    current one, for ``cost_vs_velocity_servo`` (wall time per simulated second, current over old).
    """
    _check_int("steps", steps, 100)
    _check_int("repeats", repeats, 1)
    if isinstance(episode_duration, bool) or not isinstance(episode_duration, (int, float)) or not (
            0 < episode_duration <= 600):
        raise ConfigError(f"episode_duration={episode_duration!r}: use 0 < seconds <= 600 (default 10)")
    config = config or WorldConfig()
    reference = replace(config, fidelity="reference")
    controller = controller if controller is not None else StandingController()
    _check_controller(controller)
    runs, recorded_runs, old_runs = [], [], []
    for _ in range(repeats):
        episode_s, bare_s, result = _step_cost(config, controller, steps)
        runs.append((episode_s / bare_s, episode_s, bare_s, result))
        recorded_s, recorded_bare_s, _ = _step_cost(config, controller, steps, record=True)
        recorded_runs.append((recorded_s / recorded_bare_s, recorded_s))
        if old_controller is not None:
            old_runs.append(_step_cost(WorldConfig.legacy(), old_controller, steps)[0])
    ratio, episode_s, bare_s, result = sorted(runs, key=lambda r: r[0])[len(runs) // 2]
    ratio_recorded, recorded_s = sorted(recorded_runs)[len(recorded_runs) // 2]
    old = {}
    if old_runs:
        old_s = float(np.median(old_runs))
        new_s = float(np.median([r[1] for r in runs]))
        old = {"velocity_servo_episode_step_us": old_s * 1e6, "cost_vs_velocity_servo": new_s / old_s}
    cpu = {"default": [], "reference": []}
    outcome = {}
    for _ in range(repeats):
        for side, world in (("reference", reference), ("default", config)):
            seconds, episode = _episode_cpu(world, controller, float(episode_duration))
            cpu[side].append(seconds)
            outcome[side] = episode
    median = {side: float(np.median(v)) for side, v in cpu.items()}
    steps_of = {side: max(1, round(outcome[side].duration / config.time_step)) for side in cpu}
    return {
        "bare_step_us": bare_s * 1e6,
        "episode_step_us": episode_s * 1e6,
        "ratio": ratio,
        "realtime_factor": config.time_step / episode_s,
        "episode_step_us_recorded": recorded_s * 1e6,
        "ratio_recorded": ratio_recorded,
        "steps": steps,
        "repeats": repeats,
        "episode_fell": bool(result.fell),
        "episode_invalid": result.invalid,
        "fidelity": config.fidelity,
        "episode_duration": float(episode_duration),
        "episodes_per_core_hour": 3600.0 / median["default"],
        "episodes_per_core_hour_reference": 3600.0 / median["reference"],
        "fidelity_speedup": median["reference"] / median["default"],
        "step_us": median["default"] / steps_of["default"] * 1e6,
        "step_us_reference": median["reference"] / steps_of["reference"] * 1e6,
        # The two fidelities must measure the same episode (the validation table checks many).
        "same_distance": bool(outcome["default"].distance == outcome["reference"].distance),
        **old,
    }

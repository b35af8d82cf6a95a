"""``bench sim``: the cost of an episode step against a bare ``world.step()``, measured in one run.

* episode_step_us: CPU time of a whole episode as ``run_episode`` runs it (world build, placement,
  the servo law and energy every step, sensors, checks and the controller at the control rate,
  records and metrics) divided by its physics steps;
* bare_step_us: CPU time of a bare ``world.step()`` (no Python between steps) on the same model,
  the same number of steps and the same states: a fresh world is set to the episode's state at
  every control tick, given that tick's servo velocity commands once, and stepped
  ``steps_per_control`` times keeping them (``world.step(False)``). So a walking controller is
  compared with walking contacts and active servos: DART's constraint solve costs more with
  non-zero servo commands, and a standing world would understate the physics;
* ratio = episode_step_us / bare_step_us;
* realtime_factor: simulated seconds per wall-clock second of the episode (episode_wall_step_us).

Costs are CPU time (``time.process_time``), not wall time: on a shared machine other processes
stretch wall time but not our CPU time. Each figure is the minimum over ``repeats`` runs.
"""

from __future__ import annotations

import time

import numpy as np

from symgait.robot import N_JOINTS, joint_index

from ._episode import Simulation, _check_controller, _Episode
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


def _episode(config: WorldConfig, controller, steps: int):
    wall, cpu = time.perf_counter(), time.process_time()
    episode = _Episode(Simulation(config), controller, steps * config.time_step, 0.5, True)
    episode.states = []
    result = episode.run()
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    done = max(1, round(result.duration / config.time_step))
    return cpu / done, wall / done, episode.states, result


def _bare(config: WorldConfig, states) -> float:
    sim = Simulation(config)
    skeleton, world, n = sim.model.skeleton, sim.world, config.steps_per_control
    servos = sim.servos
    elapsed = 0.0
    for positions, velocities, targets in states:
        skeleton.setPositions(positions)
        skeleton.setVelocities(velocities)
        servos.set_targets(targets)
        servos.apply()
        start = time.process_time()
        for _ in range(n):
            world.step(False)  # False: keep this tick's servo commands for all its steps
        elapsed += time.process_time() - start
    return elapsed / max(1, n * len(states))


def bench_sim(*, steps: int = 4000, repeats: int = 3, controller=None,
              config: WorldConfig | None = None) -> dict:
    """Measure the simulation's Python overhead (see the module docstring for the keys).

    controller: default a standing crouch; pass e.g. the baseline CPG to measure a walking episode.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 100:
        raise ConfigError(f"steps={steps!r}: use an integer >= 100")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ConfigError(f"repeats={repeats!r}: use an integer >= 1")
    config = config or WorldConfig()
    controller = controller if controller is not None else StandingController()
    _check_controller(controller)
    episode, wall, bare = [], [], []
    result = None
    for _ in range(repeats):
        cpu, w, states, result = _episode(config, controller, steps)
        episode.append(cpu)
        wall.append(w)
        bare.append(_bare(config, states))
    episode_s, bare_s = min(episode), min(bare)
    return {
        "bare_step_us": bare_s * 1e6,
        "episode_step_us": episode_s * 1e6,
        "ratio": episode_s / bare_s,
        "realtime_factor": config.time_step / min(wall),
        "episode_wall_step_us": min(wall) * 1e6,
        "steps": steps,
        "repeats": repeats,
        "episode_fell": bool(result.fell),
        "episode_invalid": result.invalid,
    }

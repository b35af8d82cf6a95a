"""``bench sim``: the cost of an episode step against a bare ``world.step()``, measured in one run.

The episode runs as ``run_episode`` runs it (world build, placement, the servo law and the energy
integral every physics step, sensors, checks and the controller at the control rate, records and
metrics), except that each ``world.step()`` call is also timed on its own. So, on the same model,
the same number of steps and the very same physics (walking contacts for a walking controller,
moving servos: both change DART's cost):

* bare_step_us: mean wall time of ``world.step()`` alone;
* episode_step_us: wall time of the whole episode divided by its physics steps (the two clock
  reads per step are counted in it);
* ratio = episode_step_us / bare_step_us: what Python around the physics costs;
* realtime_factor: simulated seconds per wall-clock second of the episode.

Both figures come from the same time window, so load from other processes falls on them in
proportion and the ratio stays meaningful on a shared machine; the result is the repeat with the
median ratio.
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
    start = time.perf_counter()
    episode = _Episode(Simulation(config), controller, steps * config.time_step, 0.5, True)
    episode.clock = time.perf_counter
    result = episode.run()
    wall = time.perf_counter() - start
    done = max(1, round(result.duration / config.time_step))
    return wall / done, episode.physics_time / done, result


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
    runs = []
    for _ in range(repeats):
        episode_s, bare_s, result = _episode(config, controller, steps)
        runs.append((episode_s / bare_s, episode_s, bare_s, result))
    ratio, episode_s, bare_s, result = sorted(runs, key=lambda r: r[0])[len(runs) // 2]
    return {
        "bare_step_us": bare_s * 1e6,
        "episode_step_us": episode_s * 1e6,
        "ratio": ratio,
        "realtime_factor": config.time_step / episode_s,
        "steps": steps,
        "repeats": repeats,
        "episode_fell": bool(result.fell),
        "episode_invalid": result.invalid,
    }

"""The DART simulation of the DARwIn-OP: model, world, servos, sensors and episodes.

Nothing here imports the GP: a controller is any object with ``reset()`` and
``step(t, observation) -> 20 joint targets`` (``symgait.robot.JOINT_NAMES`` order, radians).

* ``observation``: the observation layout (``SENSOR_NAMES``, ``N_SENSORS``, ``sensor_index``) every
  controller reads, plain Python;
* ``WorldConfig`` (frozen): slope or course, physics step, control period, latency, friction, the
  actuator model (``MX28Params``), the sensor model (``SensorParams``), the randomisation ranges
  (``Randomization``), fall thresholds; ``WorldConfig.legacy()`` is the model of runs made before
  December 2026; ``COURSES`` names the courses; ``terrain_of(config)`` gives the ground surface.
* ``Physics(config, seed)``: one episode's world (robot, terrain, actuators, sensors) with named
  accessors; ``episode_seed(run_seed, condition, episode)`` derives an episode's seed;
  ``with_terrain_and_pushes`` adds a drawn slope and pushes to a ``Randomization`` (numpy only, no DART).
* ``run_episode(controller, config, duration, seed=...)`` -> ``EpisodeResult`` in a fresh world;
  ``Simulation(config).run(controller, duration, seed=...)`` does the same for evaluation workers.
* ``bench.bench_sim()``: the Python overhead of an episode against bare ``world.step()``.

The names below are imported on first use (PEP 562), so that ``symgait.sim.observation`` and code that
only names the simulation (the GP engine's callers, the exporter, the walking semantics) never load
DART; ``tests/test_layout.py`` checks it in a fresh interpreter.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ._actuator import MX28Actuators, MX28Params, VelocityServos
    from ._episode import MAX_DURATION, EpisodeResult, Simulation, run_episode
    from ._metrics import LIFT_OFF, TOUCH_DOWN, GaitEvents, gait_events
    from ._model import RobotModel, load_robot, urdf_path
    from ._physics import Physics
    from ._placement import place_robot
    from ._randomize import (MODEL_RANGES, PUSH_DIRECTIONS, Randomization, episode_seed, push_window,
                             with_terrain_and_pushes)
    from ._sensing import SensorParams, Sensors, neutral_observation
    from ._world import COURSES, ConfigError, Course, Terrain, WorldConfig, build_world, terrain_of
    from .versions import CURRENT_MODEL, LEGACY_MODEL, MX28_V1_MODEL, MX28_V2_MODEL, MX28_V3_MODEL, SIM_MODEL_NAMES, SIM_MODELS

# Public name -> the private module that defines it.
_HOMES = {
    **dict.fromkeys(("MAX_DURATION", "EpisodeResult", "Simulation", "run_episode"), "_episode"),
    **dict.fromkeys(("LIFT_OFF", "TOUCH_DOWN", "GaitEvents", "gait_events"), "_metrics"),
    **dict.fromkeys(("MX28Actuators", "MX28Params", "VelocityServos"), "_actuator"),
    **dict.fromkeys(("RobotModel", "load_robot", "urdf_path"), "_model"),
    "Physics": "_physics",
    "place_robot": "_placement",
    **dict.fromkeys(("Randomization", "episode_seed", "push_window", "with_terrain_and_pushes", "PUSH_DIRECTIONS",
                     "MODEL_RANGES"), "_randomize"),
    **dict.fromkeys(("SensorParams", "Sensors", "neutral_observation"), "_sensing"),
    **dict.fromkeys(("COURSES", "ConfigError", "Course", "Terrain", "WorldConfig", "build_world", "terrain_of"),
                    "_world"),
    **dict.fromkeys(("LEGACY_MODEL", "SIM_MODELS", "CURRENT_MODEL", "MX28_V1_MODEL", "MX28_V2_MODEL", "MX28_V3_MODEL", "SIM_MODEL_NAMES"), "versions"),  # plain Python: naming them loads no DART
}

__all__ = [
    "WorldConfig", "Course", "COURSES", "ConfigError", "Terrain", "terrain_of", "build_world",
    "RobotModel", "load_robot", "urdf_path", "place_robot", "Sensors", "SensorParams", "neutral_observation",
    "MX28Params", "MX28Actuators", "VelocityServos", "Physics", "Randomization", "episode_seed",
    "push_window", "with_terrain_and_pushes", "PUSH_DIRECTIONS", "MODEL_RANGES",
    "SIM_MODELS", "LEGACY_MODEL", "CURRENT_MODEL", "MX28_V1_MODEL", "MX28_V2_MODEL", "MX28_V3_MODEL", "SIM_MODEL_NAMES",
    "EpisodeResult", "run_episode", "Simulation", "MAX_DURATION", "LIFT_OFF", "TOUCH_DOWN",
    "GaitEvents", "gait_events",
]


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{home}"), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))

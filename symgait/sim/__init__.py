"""The DART simulation of the DARwIn-OP: model, world, servos, sensors and episodes.

Nothing here imports the GP: a controller is any object with ``reset()`` and
``step(t, observation) -> 20 joint targets`` (``symgait.robot.JOINT_NAMES`` order, radians).

* ``WorldConfig`` (frozen): slope or course, physics step, control period, friction, servo gain,
  fall thresholds; ``COURSES`` names the courses; ``terrain_of(config)`` gives the ground surface.
* ``run_episode(controller, config, duration)`` -> ``EpisodeResult`` in a fresh world;
  ``Simulation(config).run(controller, duration)`` does the same for evaluation workers.
* ``bench.bench_sim()``: the Python overhead of an episode against bare ``world.step()``.
"""

from ._episode import MAX_DURATION, EpisodeResult, Simulation, run_episode
from ._metrics import LIFT_OFF, TOUCH_DOWN, GaitEvents, gait_events
from ._model import RobotModel, load_robot, urdf_path
from ._placement import place_robot
from ._sensors import Sensors, neutral_observation
from ._servo import Servos
from ._world import COURSES, ConfigError, Course, Terrain, WorldConfig, build_world, terrain_of

__all__ = [
    "WorldConfig", "Course", "COURSES", "ConfigError", "Terrain", "terrain_of", "build_world",
    "RobotModel", "load_robot", "urdf_path", "place_robot", "Servos", "Sensors", "neutral_observation",
    "EpisodeResult", "run_episode", "Simulation", "MAX_DURATION", "LIFT_OFF", "TOUCH_DOWN",
    "GaitEvents", "gait_events",
]

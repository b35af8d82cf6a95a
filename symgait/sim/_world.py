"""World configuration, terrain and the DART world built from them.

The ground is a piecewise-linear surface z = h(x) (constant across y), built as static boxes, one per
segment, whose top faces meet exactly at the breakpoints, so the surface is continuous. A uniform
slope is one segment; a course is several. The surface passes through z = 0 at x = 0, where the
robot starts; +x is forward (and uphill for a positive slope).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from types import MappingProxyType

import dartpy as dart
import numpy as np

from symgait.quoting import quoted
from symgait.robot import VELOCITY

from ._actuator import ACTUATOR_MODELS, MX28Params
from ._randomize import Randomization
from ._model import TORSO_COMS, reduce_collision
from ._sensing import SensorParams
from .versions import LEGACY_MODEL, MX28_V1_MODEL, MX28_V2_MODEL, MX28_V3_MODEL, WEBOTS_TORSO_MODELS, model_version

__all__ = ["WorldConfig", "Course", "COURSES", "Terrain", "terrain_of", "build_world", "ConfigError",
           "GROUND_NAME", "MAX_SLOPE_DEG", "FIDELITIES"]

GROUND_NAME = "ground"
MAX_SLOPE_DEG = 30.0
GROUND_WIDTH = 6.0         # m across y
_GROUND_THICKNESS = 0.2    # m
_RUNOUT = 20.0             # m of ground behind the start and beyond the last segment


class ConfigError(ValueError):
    """A world or episode parameter is out of range; the message says the accepted values."""


@dataclass(frozen=True)
class Course:
    """Segments of ground after the start, as (length m, slope deg) pairs; flat ground before x = 0.

    ``start_flat`` metres of flat ground lie between the start (x = 0) and the first segment; the
    last segment's slope continues as run-out.
    """

    segments: tuple[tuple[float, float], ...]
    start_flat: float = 0.5
    description: str = ""

    def segment_starts(self) -> list[tuple[float, float]]:
        """(x where it starts, slope) of each segment, in order."""
        starts, x = [], self.start_flat
        for length, slope in self.segments:
            starts.append((x, slope))
            x += length
        return starts

    def __post_init__(self):
        if self.start_flat < 0.2:
            raise ConfigError("Course.start_flat must be >= 0.2 m so both feet start on flat ground")
        for length, slope in self.segments:
            if not (length > 0 and abs(slope) <= MAX_SLOPE_DEG):
                raise ConfigError(f"course segment ({length}, {slope}) needs length > 0 and "
                                  f"|slope| <= {MAX_SLOPE_DEG} deg")


COURSES: MappingProxyType = MappingProxyType({
    # Short segments: the baseline gait covers about 1.3 m in 30 s.
    "updown": Course(((0.3, 5.0), (0.3, 0.0), (0.3, -5.0), (1.0, 0.0)), start_flat=0.3,
                     description="0.3 m flat, 0.3 m up at 5 deg, 0.3 m flat, 0.3 m down at 5 deg, flat"),
    "flat": Course(((1.0, 0.0),), start_flat=0.3, description="flat ground"),
})


# "reference": every collision box; "fast": only those that meet the ground while an episode runs.
FIDELITIES = ("reference", "fast")



@dataclass(frozen=True)
class WorldConfig:
    """Everything that defines an episode's world.

    slope_deg: uniform ground slope (uphill along +x; negative is downhill); must be 0 with a course or
        with a slope drawn per episode (``Randomization.slope_range``).
    course: None or a name in ``COURSES``.
    time_step: physics step (s); control_period: controller period (s), an integer multiple of it.
    latency: time (s) from a control tick's sensor reading to its targets acting on the servos, a
        multiple of time_step of at most 0.1 s (one 8 ms period: the CM-730's sync-write cycle).
    friction: Coulomb friction coefficient of ground and robot (the nominal one; randomised worlds
        scale it).
    actuator: "mx28" (the motor model, ``MX28Params``) or "velocity-servo" (the model before
        December 2026: a velocity constraint under ``kp`` capped at 2.5 N m and ``velocity_limit``).
    sensors: ``SensorParams`` (noise, bias, resolution, filters), or None for the simulator's truth.
    randomization: the ranges of each episode's world draw, or None for the nominal world.
    fall_tilt: torso tilt from vertical (rad) that counts as a fall; fall_height: CoM height above
    the ground beneath (m) below which the robot has fallen.
    fidelity: how the same model is computed. "reference": all 28 collision boxes and the numpy servo
        law; "fast": only the boxes that meet the ground before an episode ends
        (``symgait.sim._model.CONTACT_LINKS``) and the compiled servo law (``sim/_servo.c``, where a C
        compiler is). results/archive/mx28-motor-1/fidelity/ validates one against the other: bit for bit.
    torso_com: the torso's centre of mass, a name in ``symgait.sim._model.TORSO_COMS`` ("cad", or "webots" as
        models up to mx28-motor/3 had it).
    """

    slope_deg: float = 0.0
    course: str | None = None
    time_step: float = 0.001
    control_period: float = 0.008
    latency: float = 0.008
    friction: float = 1.0
    actuator: str = "mx28"
    mx28: MX28Params = MX28Params()
    sensors: SensorParams | None = SensorParams()
    randomization: Randomization | None = Randomization()
    kp: float = 49.3
    velocity_limit: float = VELOCITY
    fall_tilt: float = 1.0
    fall_height: float = 0.12
    fidelity: str = "fast"
    torso_com: str = "cad"

    @classmethod
    def legacy(cls, **changes) -> "WorldConfig":
        """The model every run before 15 December 2026 was scored by: velocity servos, no latency,
        the simulator's truth as sensors, one nominal world."""
        base = dict(actuator="velocity-servo", latency=0.0, sensors=None, randomization=None, fidelity="reference",
                    torso_com="webots")
        base.update(changes)
        return cls(**base)

    @classmethod
    def mx28_v1(cls, **changes) -> "WorldConfig":
        """The model runs made from 15 to 21 December 2026 were scored by (mx28-motor/1): the MX-28 at
        11.1 V with its speed terms as DART's implicit damping (``MX28Params.v1()``)."""
        return cls.for_model(MX28_V1_MODEL, **changes)

    @classmethod
    def mx28_v2(cls, **changes) -> "WorldConfig":
        """Model mx28-motor/2: the MX-28 motor without its gears' load-dependent friction
        (``MX28Params.v2()``), the model of runs made on 21 December 2026."""
        return cls.for_model(MX28_V2_MODEL, **changes)

    @classmethod
    def mx28_v3(cls, **changes) -> "WorldConfig":
        """Model mx28-motor/3: the current motor and gears with Webots' torso centre of mass, the model of
        runs made from 21 to 24 December 2026."""
        return cls.for_model(MX28_V3_MODEL, **changes)

    @classmethod
    def for_model(cls, version: str, **changes) -> "WorldConfig":
        """The world of a model version (``symgait.sim.versions``), e.g. the one a run was scored by."""
        if version == LEGACY_MODEL:
            return cls.legacy(**changes)
        torso = {"torso_com": "webots"} if version in WEBOTS_TORSO_MODELS else {}
        return cls(**{"mx28": MX28Params.for_model(version), **torso, **changes})

    @property
    def model_version(self) -> str:
        return model_version(self.actuator, self.mx28.implicit_damping, self.mx28.load_friction_on, self.torso_com)

    def __post_init__(self):
        if self.actuator not in ACTUATOR_MODELS:
            raise ConfigError(f"unknown actuator model {quoted(self.actuator)}; "
                              f"choose one of {', '.join(ACTUATOR_MODELS)}")
        for name, kind in (("mx28", MX28Params), ("sensors", SensorParams), ("randomization", Randomization)):
            value = getattr(self, name)
            if not (isinstance(value, kind) or (value is None and name != "mx28")):
                raise ConfigError(f"WorldConfig.{name} must be a {kind.__name__}"
                                  f"{'' if name == 'mx28' else ' or None'}, got {type(value).__name__}")
        for name in ("slope_deg", "time_step", "control_period", "latency", "friction", "kp", "velocity_limit",
                     "fall_tilt", "fall_height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"WorldConfig.{name} must be a finite number, got {quoted(value)}")
        if abs(self.slope_deg) > MAX_SLOPE_DEG:
            raise ConfigError(f"slope_deg={self.slope_deg} is out of range; use -{MAX_SLOPE_DEG} <= slope_deg "
                              f"<= {MAX_SLOPE_DEG} (positive is uphill along +x)")
        if self.course is not None:
            if self.course not in COURSES:
                raise ConfigError(f"unknown course {quoted(self.course)}; choose one of {', '.join(COURSES)} or None")
            if self.slope_deg != 0:
                raise ConfigError("a course sets its own slopes: use slope_deg=0 with course="
                                  f"{self.course!r}")
        drawn = self.randomization is not None and self.randomization.slope_range is not None
        if drawn and (self.course is not None or self.slope_deg != 0):
            raise ConfigError("randomization.slope_range draws each episode's slope: use slope_deg=0 and no course "
                              "with it")
        if not 1e-4 <= self.time_step <= 0.01:
            raise ConfigError(f"time_step={self.time_step} s is out of range; use 1e-4 .. 0.01 s (default 0.001)")
        ratio = self.control_period / self.time_step
        if self.control_period < self.time_step or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(f"control_period={self.control_period} s must be a positive integer multiple of "
                              f"time_step={self.time_step} s (default 0.008 = 8 steps of 0.001)")
        if self.sensors is not None:
            try:
                self.sensors.force_sample_mask(self.steps_per_control)
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
        steps = self.latency / self.time_step
        if not 0 <= self.latency <= 0.1 or abs(steps - round(steps)) > 1e-6:
            raise ConfigError(f"latency={self.latency} s must be a multiple of time_step={self.time_step} s "
                              "between 0 and 0.1 s (default 0.008: one control period)")
        if self.friction <= 0 or self.kp <= 0 or self.velocity_limit <= 0:
            raise ConfigError(f"friction, kp and velocity_limit must be > 0 (friction={self.friction}, "
                              f"kp={self.kp}, velocity_limit={self.velocity_limit})")
        if not 0 < self.fall_tilt < math.pi or self.fall_height <= 0:
            raise ConfigError("fall_tilt must be in (0, pi) rad and fall_height > 0 m")
        if self.torso_com not in TORSO_COMS:
            raise ConfigError(f"unknown torso_com {quoted(self.torso_com)}; choose one of {', '.join(TORSO_COMS)}")
        if self.fidelity not in FIDELITIES:
            raise ConfigError(f"unknown fidelity {quoted(self.fidelity)}; choose one of {', '.join(FIDELITIES)}")

    @property
    def steps_per_control(self) -> int:
        return int(round(self.control_period / self.time_step))

    @property
    def latency_steps(self) -> int:
        return int(round(self.latency / self.time_step))

    def to_dict(self) -> dict:
        """JSON-friendly, as saved with runs (``from_dict`` is the inverse)."""
        data = {f: getattr(self, f) for f in ("slope_deg", "course", "time_step", "control_period", "latency",
                                              "friction", "actuator", "kp", "velocity_limit", "fall_tilt",
                                              "fall_height", "fidelity", "torso_com")}
        data["mx28"] = self.mx28.to_dict()
        data["sensors"] = None if self.sensors is None else self.sensors.to_dict()
        data["randomization"] = None if self.randomization is None else self.randomization.to_dict()
        data["model_version"] = self.model_version
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "WorldConfig":
        if not isinstance(data, dict):
            raise ConfigError(f"a world configuration must be a JSON object, got {type(data).__name__}")
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(data) - known - {"model_version"}
        if unknown:
            raise ConfigError(f"unknown world settings {quoted(sorted(unknown))}")
        values = {k: v for k, v in data.items() if k in known}
        values.setdefault("torso_com", "webots")  # saved before mx28-motor/4, which added the field
        try:
            if isinstance(values.get("mx28"), dict):
                values["mx28"] = MX28Params.for_model(data.get("model_version"), **values["mx28"])
            if isinstance(values.get("sensors"), dict):
                values["sensors"] = SensorParams(**values["sensors"])
            if isinstance(values.get("randomization"), dict):
                values["randomization"] = Randomization(**values["randomization"])
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"bad world settings: {exc}") from None
        return cls(**values)


@dataclass(frozen=True)
class Terrain:
    """The ground surface z = h(x): breakpoints xs (increasing) and heights zs, linear between."""

    xs: np.ndarray
    zs: np.ndarray

    def __post_init__(self):
        # Plain-float copies for height_at, which runs at every control tick.
        object.__setattr__(self, "_x", [float(v) for v in self.xs])
        object.__setattr__(self, "_z", [float(v) for v in self.zs])
        object.__setattr__(self, "_grade", [(z1 - z0) / (x1 - x0) for x0, x1, z0, z1
                                            in zip(self._x, self._x[1:], self._z, self._z[1:])])

    def height(self, x):
        """Ground height beneath x (array or scalar); beyond the ends, the end heights."""
        return np.interp(x, self.xs, self.zs)

    def height_at(self, x: float) -> float:
        """``height`` for one float, without numpy (the sensors call it at every control tick)."""
        xs = self._x
        if x <= xs[0]:
            return self._z[0]
        if x >= xs[-1]:
            return self._z[-1]
        i = bisect_right(xs, x) - 1
        return self._z[i] + (x - xs[i]) * self._grade[i]

    def plane_under(self, x: float, radius: float):
        """(z0, grade) of the ground plane z = z0 + grade x if one segment spans x +/- radius, else None."""
        xs = self._x
        i = bisect_right(xs, x) - 1
        if i < 0 or i >= len(xs) - 1 or not (xs[i] <= x - radius and x + radius <= xs[i + 1]):
            return None
        g = self._grade[i]
        return self._z[i] - g * xs[i], g

    def slope_at(self, x: float) -> float:
        """Slope angle (rad) of the segment under x (the later one at a breakpoint)."""
        i = int(np.clip(np.searchsorted(self.xs, x, side="right") - 1, 0, len(self.xs) - 2))
        return math.atan2(self.zs[i + 1] - self.zs[i], self.xs[i + 1] - self.xs[i])

    def segments(self):
        return zip(zip(self.xs[:-1], self.zs[:-1]), zip(self.xs[1:], self.zs[1:]))


def terrain_of(config: WorldConfig) -> Terrain:
    if config.course is None:
        grade = math.tan(math.radians(config.slope_deg))
        xs = np.array([-_RUNOUT, _RUNOUT])
        return Terrain(xs, grade * xs)
    course = COURSES[config.course]
    xs, zs = [-_RUNOUT, 0.0, course.start_flat], [0.0, 0.0, 0.0]
    pieces = list(course.segments)
    last_slope = pieces[-1][1]
    pieces.append((_RUNOUT, last_slope))
    for length, slope in pieces:
        xs.append(xs[-1] + length)
        zs.append(zs[-1] + length * math.tan(math.radians(slope)))
    # Merge collinear neighbours (0 -> start_flat on flat ground) into one box each.
    keep = [0]
    for i in range(1, len(xs) - 1):
        a = (zs[i] - zs[keep[-1]]) / (xs[i] - xs[keep[-1]])
        b = (zs[i + 1] - zs[i]) / (xs[i + 1] - xs[i])
        if abs(a - b) > 1e-12:
            keep.append(i)
    keep.append(len(xs) - 1)
    return Terrain(np.array([xs[i] for i in keep]), np.array([zs[i] for i in keep]))


def _ground_skeleton(terrain: Terrain, friction: float) -> dart.dynamics.Skeleton:
    ground = dart.dynamics.Skeleton(GROUND_NAME)
    parent = None
    for (x0, z0), (x1, z1) in terrain.segments():
        length = math.hypot(x1 - x0, z1 - z0)
        angle = math.atan2(z1 - z0, x1 - x0)
        # Rotation about +y by -angle tilts the box's +x axis up by angle.
        rotation = dart.math.eulerXYZToMatrix([0.0, -angle, 0.0])
        top_middle = np.array([(x0 + x1) / 2, 0.0, (z0 + z1) / 2])
        center = top_middle + rotation @ np.array([0.0, 0.0, -_GROUND_THICKNESS / 2])
        transform = dart.math.Isometry3()
        transform.set_rotation(rotation)
        transform.set_translation(center)
        if parent is None:
            joint, body = ground.createWeldJointAndBodyNodePair()
        else:
            joint, body = ground.createWeldJointAndBodyNodePair(parent)
            # Weld transforms are relative to the parent body: compose with its inverse.
            transform = parent.getWorldTransform().inverse().multiply(transform)
        joint.setTransformFromParentBodyNode(transform)
        node = body.createShapeNode(dart.dynamics.BoxShape([length, GROUND_WIDTH, _GROUND_THICKNESS]))
        node.createVisualAspect()
        node.createCollisionAspect()
        node.createDynamicsAspect().setFrictionCoeff(friction)
        parent = body
    return ground


def build_world(config: WorldConfig, robot_skeleton, *, friction: float | None = None
                ) -> tuple[dart.simulation.World, Terrain]:
    """A fresh DART world: gravity, time step, DART collision detector, the terrain and the robot.

    friction: the ground's coefficient (default the config's; randomised worlds pass their draw).
    """
    terrain = terrain_of(config)
    world = dart.simulation.World()
    world.setGravity([0.0, 0.0, -9.81])
    world.setTimeStep(config.time_step)
    world.setCollisionDetector(dart.simulation.CollisionDetectorType.DART)
    if config.fidelity == "fast":
        reduce_collision(robot_skeleton)  # before addSkeleton: the world's collision group is built there
    world.addSkeleton(robot_skeleton)
    world.addSkeleton(_ground_skeleton(terrain, config.friction if friction is None else friction))
    return world, terrain

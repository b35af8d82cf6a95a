"""Randomised worlds: what an episode's seed draws, and how a draw is applied to a fresh world.

A gait that walks one deterministic world may walk it by luck: near its limits a 0.3 % change of
one amplitude turns a walk into a fall. So each episode draws its world from its seed (ground
friction, link masses and CoMs, servo strength and friction, the start posture, optionally a push
and the ground's slope; the sensor biases are drawn by ``Sensors.start`` from the same generator), and
a claim about a controller is a rate over such episodes. The push and the slope are drawn after the
rest, and only when asked for, so a world without them draws what it drew before they existed.

The seed is an argument of the episode, never the wall clock: ``episode_seed(run_seed, condition,
episode)`` derives it from the run's seed and the condition and episode indices, so every genome of
a run meets the same worlds (common random numbers: the fitness cache stays valid) whatever the
evaluation order or the number of workers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from symgait.quoting import quoted

__all__ = ["Randomization", "WorldDraw", "episode_seed", "draw_world", "push_window", "with_terrain_and_pushes",
           "PUSH_DIRECTIONS", "PUSH_START", "MAX_DRAWN_SLOPE", "MODEL_RANGES"]

# How a push's direction is drawn: a uniform angle, one of the four axes (exact unit vectors: forward, left,
# back, right), or always the push from one side (the force points away from that side: from the front pushes
# backwards). A fixed side draws the same numbers as "axes", so its worlds are those of every other side but
# for the push's direction: four sides' rates are a paired comparison.
_AXES = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))
_FROM_SIDE = {"from-front": (-1.0, 0.0), "from-back": (1.0, 0.0), "from-left": (0.0, -1.0), "from-right": (0.0, 1.0)}
PUSH_DIRECTIONS = ("uniform", "axes", *_FROM_SIDE)
# The earliest push of an episode's window (s): the robot has stood (0.5 s) and started its ramp-in.
PUSH_START = 2.0
# The push ends this long before the episode does (s), so the episode sees the robot recover or fall.
_PUSH_END_MARGIN = 1.0
MAX_DRAWN_SLOPE = 30.0  # deg, as WorldConfig's slope_deg
# The ranges of the model's own randomisation, which a task or a command may change by name.
MODEL_RANGES = ("friction", "mass", "com_offset", "strength", "joint_friction", "posture")


@dataclass(frozen=True)
class Randomization:
    """Ranges of the per-episode draws (uniform; relative figures are fractions of nominal).

    friction: ground-and-sole friction coefficient scale, in [1 - friction, 1 + friction]
        (a varnished floor to a carpet: the coefficient of 1.0 spans 0.8-1.2 by default);
    mass: each link's mass scale, 1 +/- mass (the model's masses come from CAD-derived Webots data;
        cables and screws are not in it);
    com_offset: each link's CoM shift per axis (m);
    strength: each servo's stall torque scale, 1 +/- strength (MX-28 units and a battery between
        full and 10.5 V differ by about that);
    joint_friction: each servo's Coulomb friction scale, in [1 - joint_friction, 1 + joint_friction];
    posture: each joint's start angle offset (rad), on top of the controller's posture;
    push_force: a horizontal push on the torso (N; 0 turns pushes off) of ``push_duration`` s at a
        uniform time in ``push_window`` s; a tuple of magnitudes draws one of them per episode;
    push_directions: "uniform" (a uniform angle), "axes" (front, back, left or right, each a quarter
        of the episodes) or one side, e.g. "from-front" (every push from there: a backward force);
    slope_range: None, or (low, high) degrees: each episode's ground is a uniform slope drawn in it
        (it replaces ``WorldConfig.slope_deg``, which must then be 0).
    """

    friction: float = 0.2
    mass: float = 0.05
    com_offset: float = 0.002
    strength: float = 0.1
    joint_friction: float = 0.5
    posture: float = 0.01
    push_force: float | tuple[float, ...] = 0.0
    push_duration: float = 0.1
    push_window: tuple[float, float] = (2.0, 8.0)
    push_directions: str = "uniform"
    slope_range: tuple[float, float] | None = None

    def __post_init__(self):
        self._check_terrain_and_pushes()
        for f in fields(self):
            if f.name in ("push_directions", "slope_range"):
                continue
            value = getattr(self, f.name)
            values = value if f.name == "push_window" or isinstance(value, tuple) else (value,)
            if f.name == "push_window":
                values = tuple(value)
                object.__setattr__(self, "push_window", values)
                if len(values) != 2:
                    raise ValueError("Randomization.push_window must be (start, end) in seconds")
            for v in values:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                    raise ValueError(f"Randomization.{f.name} must be finite and >= 0, got {quoted(value)}")
        for name in ("friction", "mass", "strength", "joint_friction"):
            if getattr(self, name) >= 1:
                raise ValueError(f"Randomization.{name}={getattr(self, name)} is a relative range: use 0 <= value < 1")
        if self.push_window[1] < self.push_window[0]:
            raise ValueError("Randomization.push_window must be (start, end) with start <= end")

    def _check_terrain_and_pushes(self) -> None:
        force = self.push_force
        if isinstance(force, (list, tuple)):
            if not force:
                raise ValueError("Randomization.push_force must be a number of newtons or a non-empty list of them")
            # one magnitude is a number, as before magnitudes could be listed: the same world, the same record
            force = tuple(force) if len(force) > 1 else force[0]
            object.__setattr__(self, "push_force", force)
        if self.push_directions not in PUSH_DIRECTIONS:
            raise ValueError(f"Randomization.push_directions must be one of {', '.join(PUSH_DIRECTIONS)}, "
                             f"got {quoted(self.push_directions)}")
        if self.slope_range is None:
            return
        bounds = tuple(self.slope_range) if isinstance(self.slope_range, (list, tuple)) else ()
        if len(bounds) != 2 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in bounds):
            raise ValueError(f"Randomization.slope_range must be null or (low, high) in degrees, "
                             f"got {quoted(self.slope_range)}")
        low, high = (float(v) for v in bounds)
        if not -MAX_DRAWN_SLOPE <= low <= high <= MAX_DRAWN_SLOPE:
            raise ValueError(f"Randomization.slope_range ({low:g}, {high:g}) must have low <= high, both within "
                             f"+/-{MAX_DRAWN_SLOPE:g} degrees")
        object.__setattr__(self, "slope_range", (low, high))

    @property
    def push_forces(self) -> tuple[float, ...]:
        """The magnitudes an episode's push is drawn from (empty: no push; a listed 0 is a push of none)."""
        forces = self.push_force if isinstance(self.push_force, tuple) else (self.push_force,)
        return tuple(float(f) for f in forces) if max(forces) > 0 else ()

    def drawn_terrain(self) -> list[str]:
        """What these worlds draw beyond the model's own randomisation, in words: e.g. ["slopes drawn in
        [-10, +10] degrees", "pushed by 5 N (from-left)"]; empty when they draw neither."""
        parts = []
        if self.slope_range is not None:
            parts.append("slopes drawn in [{:+g}, {:+g}] degrees".format(*self.slope_range))
        if self.push_forces:
            side = "" if self.push_directions == "uniform" else f" ({self.push_directions})"
            parts.append(f"pushed by {', '.join(f'{f:g}' for f in self.push_forces)} N{side}")
        return parts

    def to_dict(self) -> dict:
        data = asdict(self)
        data["push_window"] = list(self.push_window)
        if isinstance(self.push_force, tuple):
            data["push_force"] = list(self.push_force)
        if self.slope_range is not None:
            data["slope_range"] = list(self.slope_range)
        return data


def with_terrain_and_pushes(randomization: Randomization, duration: float, *, slope_range=None, pushes=(),
                            push_directions: str = "uniform", push_duration: float = 0.1,
                            ranges=None) -> Randomization:
    """``randomization`` with a drawn slope, pushes within episodes of ``duration`` s and the model's
    ranges changed by name (``MODEL_RANGES``); ValueError names what is wrong. Nothing asked for,
    nothing changed: the same object, the same worlds."""
    ranges = dict(ranges or {})
    unknown = sorted(set(ranges) - set(MODEL_RANGES))
    if unknown:
        raise ValueError(f"unknown randomisation range {quoted(unknown[0])}; choose from {', '.join(MODEL_RANGES)}")
    changes = dict(ranges)
    if pushes:
        if not (isinstance(push_duration, (int, float)) and 0 < push_duration <= duration / 2):
            raise ValueError(f"a push lasts more than 0 s and at most half the episode ({duration:g} s), "
                             f"got {quoted(push_duration)} s")
        changes.update(push_force=tuple(pushes), push_directions=push_directions, push_duration=push_duration,
                       push_window=push_window(duration, push_duration))
    if slope_range is not None:
        changes["slope_range"] = slope_range
    return replace(randomization, **changes) if changes else randomization


def push_window(duration: float, push_duration: float = 0.1) -> tuple[float, float]:
    """The window of push instants within an episode of ``duration`` s: from ``PUSH_START`` (or half
    the episode, if shorter) to ``_PUSH_END_MARGIN`` s before the push would reach the end."""
    start = min(PUSH_START, duration / 2)
    return start, max(start, duration - push_duration - _PUSH_END_MARGIN)


@dataclass(frozen=True)
class WorldDraw:
    """One episode's concrete world."""

    friction_scale: float
    mass_scale: np.ndarray       # per body node
    com_offset: np.ndarray       # per body node, 3
    strength: np.ndarray         # per joint (JOINT_NAMES order)
    joint_friction: np.ndarray   # per joint
    posture: np.ndarray          # per joint (rad)
    push_time: float | None
    push: np.ndarray | None      # world-frame force (N)
    slope_deg: float | None = None  # the drawn ground slope (None: the config's)


def episode_seed(run_seed: int, condition: int, episode: int) -> int:
    """The seed of episode ``episode`` of condition ``condition`` of a run seeded ``run_seed``."""
    for name, value in (("run_seed", run_seed), ("condition", condition), ("episode", episode)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {quoted(value)}")
    return int(np.random.SeedSequence([int(run_seed), int(condition), int(episode)]).generate_state(1)[0])


def draw_world(rng: np.random.Generator, randomization: Randomization | None, *, n_bodies: int,
               n_joints: int) -> WorldDraw:
    """The world of one episode; ``None`` draws the nominal world (and consumes nothing from rng)."""
    if randomization is None:
        return WorldDraw(1.0, np.ones(n_bodies), np.zeros((n_bodies, 3)), np.ones(n_joints),
                         np.ones(n_joints), np.zeros(n_joints), None, None)
    r = randomization
    friction = 1.0 + rng.uniform(-r.friction, r.friction)
    mass = 1.0 + rng.uniform(-r.mass, r.mass, n_bodies)
    com = rng.uniform(-r.com_offset, r.com_offset, (n_bodies, 3))
    strength = 1.0 + rng.uniform(-r.strength, r.strength, n_joints)
    joint_friction = 1.0 + rng.uniform(-r.joint_friction, r.joint_friction, n_joints)
    posture = rng.uniform(-r.posture, r.posture, n_joints)
    push_time, push, slope = None, None, None
    forces = r.push_forces
    if forces:
        push_time = float(rng.uniform(*r.push_window))
        if r.push_directions != "uniform":
            x, y = _AXES[int(rng.integers(4))]
            x, y = _FROM_SIDE.get(r.push_directions, (x, y))
        else:
            angle = rng.uniform(0.0, 2 * math.pi)
            x, y = math.cos(angle), math.sin(angle)
        # one magnitude draws nothing: the worlds of a single push force are those drawn before lists
        force = forces[int(rng.integers(len(forces)))] if len(forces) > 1 else forces[0]
        push = np.array([x, y, 0.0]) * force
    if r.slope_range is not None:
        slope = float(rng.uniform(*r.slope_range))
    return WorldDraw(float(friction), mass, com, strength, joint_friction, posture, push_time, push, slope)

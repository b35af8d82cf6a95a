"""Episodes: place the robot, run a controller on the servos, measure the gait.

A controller is any object with ``reset()`` and ``step(t, observation) -> 20 joint targets``
(radians, ``symgait.robot.JOINT_NAMES`` order); the simulation knows nothing else about it.

Timing: the servo law runs every physics step; ``controller.step`` runs every control period with
the observation at that instant, and its targets hold until the next call. The duration is rounded
up to whole control periods. Out-of-range targets are clamped to the joint limits (as the MX-28
firmware clamps goal positions); the fraction of control ticks with a clamped target is reported.
A controller that raises, or returns a non-finite value or not 20 numbers, ends the episode with
``invalid`` set; so does a state that blows up (non-finite positions, a generalized velocity
vector longer than 200 rad/s or m/s, the torso leaving the world). ``run_episode`` never raises for
these, and every episode is bounded by its fixed number of physics steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from symgait.robot import JOINT_NAMES, LOWER, N_JOINTS, UPPER
from symgait.sensors import N_SENSORS, SENSOR_NAMES, sensor_index

from ._metrics import gait_events, wrap_angle
from ._model import load_robot
from ._placement import place_robot
from ._sensors import GRAVITY, Sensors, neutral_observation
from ._servo import Servos
from ._world import ConfigError, WorldConfig, build_world

__all__ = ["EpisodeResult", "run_episode", "Simulation", "MAX_DURATION", "MAX_SPEED"]

MAX_DURATION = 3600.0   # s of simulated time per episode
MAX_SPEED = 200.0       # rad/s or m/s: faster means the state blew up
_WORLD_HALF_WIDTH = 2.5  # m: the ground is 6 m wide
_RECORD_EXTRA = ("force_total", "sole_x_l", "sole_x_r")

_COM_X, _CLEAR_L = sensor_index("com_x"), sensor_index("clear_l")


@dataclass(frozen=True)
class EpisodeResult:
    """What an episode measured.

    distance: forward displacement of the CoM along the course, measured horizontally along +x
        (on a slope the path along the incline is longer by 1/cos(slope)); up to the fall if it fell.
    velocity: mean forward CoM velocity after the settle time:
        (x(end) - x(settle)) / (t_end - settle) (m/s); 0 if the episode ended before the settle time.
    lateral_drift: |y(end) - y(start)| of the CoM (m). heading_change: torso yaw change (rad, +left).
    fell, fall_time: torso tilt above ``fall_tilt`` or CoM below ``fall_height`` (the episode stops).
    invalid: None, or why the episode was aborted (controller fault or blown-up state).
    duration: simulated time (s). energy: mechanical work of the servos, sum over joints of
        the integral of |tau * qdot| dt (J). cost_of_transport: energy / (m g distance), None if
        distance <= 0.
    stride_duration, stride_length: mean time (s) and forward distance (m) between successive
        touchdowns of the same foot, detected from sole clearance after the settle time (None
        without a full stride); step_count: touchdowns of both feet; duty_factor: mean fraction of
        time each foot is in stance (1.0 standing still).
    clamped_fraction: fraction of control ticks where at least one target was clamped to a limit.
    timeseries: one row per control tick (t, the observation in SENSOR_NAMES order, target_<joint>,
        force_total in N, sole_x_l/r), or None with ``record=False``.
    """

    distance: float
    velocity: float
    lateral_drift: float
    heading_change: float
    fell: bool
    fall_time: float | None
    invalid: str | None
    duration: float
    energy: float
    cost_of_transport: float | None
    stride_length: float | None
    stride_duration: float | None
    duty_factor: float | None
    step_count: int
    clamped_fraction: float
    timeseries: pd.DataFrame | None = None

    def metrics(self) -> dict:
        """The scalar results as a JSON-friendly dict (no time series)."""
        return {k: v for k, v in self.__dict__.items() if k != "timeseries"}


def _check_controller(controller) -> None:
    for method in ("reset", "step"):
        if not callable(getattr(controller, method, None)):
            raise ConfigError(f"controller {controller!r} has no {method}() method; a controller needs "
                              "reset() and step(t, observation) -> 20 joint targets")


def _check_args(duration, settle_time) -> None:
    for name, value in (("duration", duration), ("settle_time", settle_time)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number of seconds, got {value!r}")
    if not 0 < duration <= MAX_DURATION:
        raise ConfigError(f"duration={duration} s is out of range; use 0 < duration <= {MAX_DURATION:g} s")
    if settle_time < 0:
        raise ConfigError(f"settle_time={settle_time} must be >= 0 s")


def _targets_or_reason(raw, t: float):
    """(targets, None) or (None, reason) for a controller's output (the fast path is two checks)."""
    if type(raw) is np.ndarray and raw.dtype == np.float64 and raw.shape == (N_JOINTS,):
        q = raw
    else:
        try:
            q = np.asarray(raw, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            return None, f"controller returned non-numeric targets at t={t:.3f} s ({exc})"
        if q.shape != (N_JOINTS,):
            return None, (f"controller returned targets of shape {q.shape} at t={t:.3f} s; "
                          f"expected {N_JOINTS} in JOINT_NAMES order")
    if not math.isfinite(q.sum()):  # the sum is finite only if every entry is
        bad = ~np.isfinite(q)
        return None, f"controller returned a non-finite target for {JOINT_NAMES[int(np.argmax(bad))]} at t={t:.3f} s"
    return q, None


class Simulation:
    """A world for one configuration, reusable across episodes (for evaluation workers).

    Each ``run`` starts from the same state: the world is rebuilt from the URDF text (about 2.5 ms of
    CPU, under 0.1 % of a 10 s episode), so every episode is bit-identical to one in a fresh world.
    (Resetting the old world instead gave identical results in a trial, but a rebuild cannot carry
    state over by construction, and saves nothing that matters.)
    """

    def __init__(self, config: WorldConfig | None = None):
        if config is None:
            config = WorldConfig()
        if not isinstance(config, WorldConfig):
            raise ConfigError(f"config must be a WorldConfig, got {type(config).__name__}")
        self.config = config
        self._build()

    def _build(self) -> None:
        config = self.config
        self.model = load_robot(friction=config.friction, velocity_limit=config.velocity_limit)
        self.world, self.terrain = build_world(config, self.model.skeleton)
        self.servos = Servos(self.model, kp=config.kp, velocity_limit=config.velocity_limit)
        self.sensors = Sensors(self.model, self.world, self.terrain, control_period=config.control_period)
        self._fresh = True

    def run(self, controller, duration: float = 10.0, *, record: bool = True,
            settle_time: float = 0.5) -> EpisodeResult:
        """Run one episode of ``duration`` s; see the module docstring for the rules."""
        _check_controller(controller)
        _check_args(duration, settle_time)
        if not self._fresh:
            self._build()
        self._fresh = False
        return _Episode(self, controller, float(duration), float(settle_time), record).run()


def run_episode(controller, config: WorldConfig | None = None, duration: float = 10.0, *,
                record: bool = True, settle_time: float = 0.5) -> EpisodeResult:
    """Run ``controller`` for ``duration`` s in a fresh world built from ``config``.

    settle_time: the initial stand (s) excluded from the velocity and gait-event measures (GaitSpec's
    default stand_time is 0.5 s).
    """
    _check_controller(controller)
    _check_args(duration, settle_time)
    return Simulation(config).run(controller, duration, record=record, settle_time=settle_time)


class _Episode:
    def __init__(self, sim: Simulation, controller, duration: float, settle_time: float, record: bool):
        self.sim, self.controller = sim, controller
        self.duration, self.settle_time, self.record = duration, settle_time, record
        config = sim.config
        self.dt = config.time_step
        self.steps_per_control = config.steps_per_control
        self.n_ticks = max(1, int(math.ceil(duration / config.control_period - 1e-9)))
        self.clock = None        # bench_sim sets a clock to time world.step() inside the episode
        self.physics_time = 0.0

    def _initial_posture(self):
        controller = self.controller
        try:
            controller.reset()
            raw = controller.step(0.0, neutral_observation())
            q0, reason = _targets_or_reason(raw, 0.0)
            controller.reset()
        except Exception as exc:  # noqa: BLE001 - any controller fault ends the episode, never raises
            return None, f"controller raised {type(exc).__name__} before the start: {exc}"
        if q0 is None:
            return None, reason
        return np.clip(q0, LOWER, UPPER), None

    def run(self) -> EpisodeResult:
        sim, config = self.sim, self.sim.config
        model, world, terrain, servos, sensors = sim.model, sim.world, sim.terrain, sim.servos, sim.sensors
        skeleton = model.skeleton
        q0, invalid = self._initial_posture()
        place_robot(model, terrain, np.zeros(N_JOINTS) if q0 is None else q0)
        servos.set_targets(np.zeros(N_JOINTS) if q0 is None else q0)
        sensors.start()
        yaw_start = None

        n_rows = self.n_ticks + 1
        obs_log = np.full((n_rows, N_SENSORS), np.nan)
        target_log = np.full((n_rows, N_JOINTS), np.nan)
        extra_log = np.full((n_rows, len(_RECORD_EXTRA)), np.nan)
        t_log = np.full(n_rows, np.nan)
        obs = np.zeros(N_SENSORS)
        n_dofs = skeleton.getNumDofs()
        work = 0.0
        q_log = np.zeros((self.steps_per_control + 1, n_dofs))
        impulse_log = np.zeros((self.steps_per_control, n_dofs))
        fell, fall_time, clamped = False, None, 0
        steps_per_control, dt, control_period = self.steps_per_control, self.dt, config.control_period
        x_min, x_max = terrain.xs[0] + 0.5, terrain.xs[-1] - 0.5
        controller, clock, physics_time = self.controller, self.clock, 0.0
        targets = servos.targets
        step, positions, set_commands = world.step, skeleton.getPositions, skeleton.setCommands
        impulses, kp = skeleton.getJointConstraintImpulses, servos.kp

        row = 0
        ticks_done = 0
        for tick in range(self.n_ticks + 1):
            t = tick * control_period
            sensors.read(obs)
            if yaw_start is None:
                yaw_start = sensors.yaw
            t_log[row] = t
            obs_log[row] = obs
            extra_log[row] = (sensors.force_total, sensors.sole_centers[0][0], sensors.sole_centers[1][0])
            target_log[row] = targets
            row += 1
            if invalid is not None:
                break
            invalid = self._blown_up(sensors, terrain, x_min, x_max)
            if invalid is not None:
                break
            if sensors.tilt > config.fall_tilt or obs[_COM_X + 2] < config.fall_height:
                fell, fall_time = True, t
                break
            if tick == self.n_ticks:
                break
            try:
                raw = controller.step(t, obs.copy())
            except Exception as exc:  # noqa: BLE001 - a controller fault is a result, not a crash
                invalid = f"controller raised {type(exc).__name__} at t={t:.3f} s: {exc}"
                break
            q, invalid = _targets_or_reason(raw, t)
            if q is None:
                break
            targets = np.minimum(np.maximum(q, LOWER), UPPER)
            if (targets != q).any():
                clamped += 1
            servos.set_targets(targets)
            target_log[row - 1] = targets
            # The servo law, inlined from Servos.apply (the same expression; DART clips it to the
            # velocity limits), and the positions
            # and servo impulses of every step for the energy: DART integrates q += dt * qdot,
            # so |tau qdot| dt = |impulse * (q_after - q_before)| / dt, one numpy pass per tick.
            kp_targets = servos.kp_targets
            if clock is None:
                for i in range(steps_per_control):
                    q = positions()
                    q_log[i] = q
                    set_commands(kp_targets - kp * q)
                    step()
                    impulse_log[i] = impulses()
            else:  # the benchmark's copy of the loop above: also times world.step() alone
                for i in range(steps_per_control):
                    q = positions()
                    q_log[i] = q
                    set_commands(kp_targets - kp * q)
                    start = clock()
                    step()
                    physics_time += clock() - start
                    impulse_log[i] = impulses()
            q_log[steps_per_control] = positions()
            work += float(np.abs(impulse_log * (q_log[1:] - q_log[:-1])).sum())
            ticks_done += 1

        self.physics_time = physics_time
        n = row
        duration = ticks_done * steps_per_control * dt
        return self._result(t_log[:n], obs_log[:n], target_log[:n], extra_log[:n], fell, fall_time,
                            invalid, duration, work / dt, clamped, ticks_done, yaw_start, sensors.yaw,
                            model.mass)

    @staticmethod
    def _blown_up(sensors, terrain, x_min, x_max):
        speed = sensors.speed
        if not (speed < MAX_SPEED and math.isfinite(sensors.state_sum)):
            if not math.isfinite(speed):
                return "state blew up: non-finite velocities"
            if speed >= MAX_SPEED:
                return f"state blew up: generalized velocity norm above {MAX_SPEED:g}"
            return "state blew up: non-finite positions"
        x, y, z = sensors.torso_position
        if not (x_min < x < x_max and -_WORLD_HALF_WIDTH < y < _WORLD_HALF_WIDTH
                and -0.5 < z - terrain.height_at(x) < 3.0):
            return f"robot left the world (torso at x={x:.2f}, y={y:.2f}, z={z:.2f} m)"
        return None

    def _result(self, t, obs, targets, extra, fell, fall_time, invalid, duration, energy, clamped, ticks,
                yaw_start, yaw_end, mass) -> EpisodeResult:
        com_x, com_y = obs[:, _COM_X], obs[:, _COM_X + 1]
        distance = float(com_x[-1] - com_x[0])
        settle = self.settle_time
        after = np.nonzero(t >= settle)[0]
        if after.size and t[-1] - t[after[0]] > 0:
            velocity = float((com_x[-1] - com_x[after[0]]) / (t[-1] - t[after[0]]))
        else:
            velocity = 0.0
        events = gait_events(t, obs[:, _CLEAR_L:_CLEAR_L + 2], extra[:, 1:3], settle_time=settle)
        cot = energy / (mass * GRAVITY * distance) if distance > 0 else None
        timeseries = None
        if self.record:
            columns = ["t", *SENSOR_NAMES, *(f"target_{j}" for j in JOINT_NAMES), *_RECORD_EXTRA]
            timeseries = pd.DataFrame(np.column_stack([t, obs, targets, extra]), columns=columns)
        return EpisodeResult(
            distance=distance, velocity=velocity, lateral_drift=float(abs(com_y[-1] - com_y[0])),
            heading_change=float(wrap_angle(yaw_end - yaw_start)), fell=fell, fall_time=fall_time,
            invalid=invalid, duration=float(duration), energy=energy, cost_of_transport=cot,
            stride_length=events.stride_length, stride_duration=events.stride_duration,
            duty_factor=events.duty_factor, step_count=events.step_count,
            clamped_fraction=clamped / ticks if ticks else 0.0, timeseries=timeseries)

"""What the simulated DARwIn-OP can do, checked against what the real robot does (``symgait bench model``).

The simulation is the ground truth that evolution exploits, so it is checked against the robot's
capabilities, not only its datasheets:

* **one-leg stance**: the robot shifts its body over one foot and lifts the other (a scripted, static
  posture sequence), as it does to kick; the lifted sole must stay >= 20 mm up for 10 s without a fall;
* **factory gait**: the ROBOTIS walking module (``robotis``) at its default config with forward steps of
  10 and 20 mm walks 30 s in >= 9 of 10 randomised worlds, its median swing clearance >= 20 mm (half its
  commanded 40 mm: the servos lag) and its speed 50-110 % of what its step geometry gives;
* **no scooting**: the same gait stepping in place (no forward step) moves < 10 mm/s;
* **servo alone**: one MX-28 on a pendulum of known inertia, a step of its goal: its peak speed against
  the datasheet's no-load speed, its static error under a known load against the duty gain it cites;
* **envelope**: no physics step of any of these episodes drives a joint beyond its torque-speed line.

Each check is a ``Check`` with its figure, its threshold and whether it passed. Nothing here changes the
model: a failing check is a finding (``results/model/``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from symgait.robot import N_JOINTS, anatomical_sign, joint_index, leg_joint

__all__ = ["Check", "OneLegStance", "one_leg_stance", "factory_gait", "no_scooting", "servo_alone",
           "envelope", "run_checks", "step_geometry_speed"]


@dataclass(frozen=True)
class Check:
    """One capability: ``value`` (in ``unit``) against ``threshold`` (a readable condition)."""

    name: str
    figure: str
    value: float | None
    unit: str
    threshold: str
    passed: bool
    detail: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


class OneLegStance:
    """A scripted controller: crouch, shift the body over the left foot, lift the right one, hold.

    Anatomical angles (``symgait.robot``): the crouch keeps the soles flat, the shift rolls both legs
    at hip and ankle (a parallelogram: the feet stay flat), the lift flexes the right knee with half of
    it off hip and ankle pitch (the sole stays level). Half-cosine ramps: shift over ``shift_time``,
    then the lift over ``lift_time``.
    """

    sensor_inputs = ()

    def __init__(self, *, crouch=0.35, lean=0.1, shift=0.3, lift=1.2, shift_time=(1.0, 2.0),
                 lift_time=(2.5, 3.5)):
        self.crouch, self.lean, self.shift, self.lift = crouch, lean, shift, lift
        self.shift_time, self.lift_time = shift_time, lift_time
        self.hold_from = lift_time[1] + 0.5

    def reset(self) -> None:
        """Stateless: the posture is a function of time."""

    @staticmethod
    def _ramp(t, span):
        a, b = span
        s = min(max((t - a) / (b - a), 0.0), 1.0)
        return 0.5 - 0.5 * math.cos(math.pi * s)

    def step(self, t: float, observation) -> np.ndarray:
        shift = self.shift * self._ramp(t, self.shift_time)
        lift = self.lift * self._ramp(t, self.lift_time)
        a = self.crouch
        angles = {}
        for side in "lr":
            angles[("hip_pitch", side)] = -a - self.lean
            angles[("knee", side)] = 2 * a
            angles[("ankle_pitch", side)] = -a
            angles[("hip_roll", side)] = -shift      # the feet to -y of the body: the body over the left foot
            angles[("ankle_roll", side)] = shift
        angles[("hip_pitch", "r")] -= lift / 2
        angles[("knee", "r")] += lift
        angles[("ankle_pitch", "r")] -= lift / 2
        q = np.zeros(N_JOINTS)
        for (dof, side), angle in angles.items():
            q[joint_index(leg_joint(dof, side))] = anatomical_sign(dof, side) * angle
        return q


def one_leg_stance(config=None, *, hold=10.0, min_lift=0.020, seed=0) -> tuple[Check, object]:
    """The robot on its left leg: the right sole's lowest height over the hold, and whether it fell."""
    from symgait.sim import WorldConfig, run_episode

    config = WorldConfig(randomization=None) if config is None else config
    controller = OneLegStance()
    result = run_episode(controller, config, duration=controller.hold_from + hold, seed=seed, record=True)
    ts = result.timeseries
    held = ts[ts.t >= controller.hold_from]
    lift = float(held.clear_r.min()) if len(held) else 0.0
    ok = not result.fell and result.invalid is None and lift >= min_lift and len(held) > 0
    check = Check("one-leg stance", "lowest lift of the raised sole over the hold", lift * 1000, "mm",
                  f">= {min_lift * 1000:g} mm for {hold:g} s, no fall", ok,
                  {"fell": result.fell, "fall_time": result.fall_time, "hold_s": hold,
                   "load_stance": float(held.load_l.mean()) if len(held) else None})
    return check, result


def step_geometry_speed(params) -> float:
    """m/s the walking module's foot trajectories give without slip: in each single support the stance
    foot moves 2 x_move back relative to the hip (from +x_move to -x_move), two steps a period."""
    return 4 * params.x_move / 1000.0 / (params.period_time / 1000.0)


def _robotis_rate(x_move: float, *, condition: int, episodes: int, duration: float, seed):
    """The walking module's default config with forward step ``x_move`` (mm) on ``episodes``
    randomised worlds of ``seed`` (default the claims' seed) and ``condition``: (params, EpisodeRate)."""
    from symgait.runs import EVALUATION_SEED
    from symgait.sim import WorldConfig
    from symgait.walking import RobotisController, RobotisParams, run_rate

    params = RobotisParams().with_values({"x_move": x_move})
    seed = EVALUATION_SEED if seed is None else seed
    return params, run_rate(RobotisController(params), WorldConfig(), duration, episodes=episodes, seed=seed,
                            condition=condition)


def _gait_detail(rate, duration) -> dict:
    results = rate.results
    return {"up": sum(1 for r in results if not r.fell and r.invalid is None), "episodes": rate.n,
            "walked": rate.successes, "duration": duration, "seeds": list(rate.seeds),
            "clearance_per_episode_mm": [None if r.swing_clearance is None else r.swing_clearance * 1000
                                         for r in results],
            "duty_factor": [r.duty_factor for r in results], "stride_duration": [r.stride_duration for r in results]}


def factory_gait(x_move: float, *, episodes=10, duration=30.0, seed=None, min_share=0.9, min_clearance=0.020,
                 speed_band=(0.5, 1.1)) -> tuple[Check, list]:
    """The ROBOTIS walking module at its default config with forward step ``x_move`` (mm): up in
    ``min_share`` of the worlds (9 of 10)."""
    params, rate = _robotis_rate(x_move, condition=0, episodes=episodes, duration=duration, seed=seed)
    min_walked = math.ceil(min_share * episodes - 1e-9)
    up = [r for r in rate.results if not r.fell and r.invalid is None]
    clearance = rate.median("swing_clearance") or 0.0
    geometry = step_geometry_speed(params)
    velocity = float(np.mean([r.velocity for r in up])) if up else 0.0
    ratio = velocity / geometry if geometry > 0 else None
    ok = (len(up) >= min_walked and clearance >= min_clearance
          and ratio is not None and speed_band[0] <= ratio <= speed_band[1])
    check = Check(f"factory gait, {x_move:g} mm steps", "worlds stayed up; median swing clearance; speed / geometry",
                  clearance * 1000, "mm",
                  f">= {min_walked} of {episodes} up, clearance >= {min_clearance * 1000:g} mm, "
                  f"speed {speed_band[0]:.0%}-{speed_band[1]:.0%} of {geometry:.4f} m/s", ok,
                  {**_gait_detail(rate, duration), "velocity": velocity, "geometry_speed": geometry,
                   "speed_ratio": ratio})
    return check, list(rate.results)


def no_scooting(*, episodes=10, duration=30.0, seed=None, max_speed=0.010) -> tuple[Check, list]:
    """The walking module stepping in place: how fast it moves without a forward step."""
    _, rate = _robotis_rate(0.0, condition=1, episodes=episodes, duration=duration, seed=seed)
    up = [r for r in rate.results if not r.fell and r.invalid is None]
    speed = float(np.mean([abs(r.velocity) for r in up])) if up else None
    ok = bool(up) and speed < max_speed
    check = Check("no scooting", "mean |forward speed| stepping in place", None if speed is None else speed * 1000,
                  "mm/s", f"< {max_speed * 1000:g} mm/s", ok, _gait_detail(rate, duration))
    return check, list(rate.results)


def _servo_on_arm(params, *, mass: float, length: float, gravity: float, goal: float, steps: int,
                  time_step: float):
    """One MX-28 turning an arm of ``mass`` at ``length`` about y towards ``goal`` (rad) for ``steps``
    physics steps: the times, positions and velocities after each step."""
    import dartpy as dart

    from symgait.sim import MX28Actuators

    skeleton = dart.dynamics.Skeleton("servo-bench")
    props = dart.dynamics.RevoluteJointProperties()
    props.mName, props.mAxis = "horn", [0.0, 1.0, 0.0]
    _, body = skeleton.createRevoluteJointAndBodyNodePair(None, props, dart.dynamics.BodyNodeProperties())
    inertia = dart.dynamics.Inertia()
    inertia.setMass(mass)
    inertia.setLocalCOM([length, 0.0, 0.0])
    inertia.setMoment(np.eye(3) * 1e-6)
    body.setInertia(inertia)
    world = dart.simulation.World()
    world.setGravity([0.0, 0.0, -gravity])
    world.setTimeStep(time_step)
    world.addSkeleton(skeleton)
    servo = MX28Actuators(skeleton, [0], params, compiled=False)
    servo.set_goal(np.array([goal]))
    q, w = np.zeros(steps), np.zeros(steps)
    for i in range(steps):
        servo.apply(skeleton.getPositions())
        world.step()
        q[i], w[i] = skeleton.getPositions()[0], skeleton.getVelocities()[0]
    return time_step * np.arange(1, steps + 1), q, w


def servo_alone(params=None, *, time_step=0.001) -> list[Check]:
    """One MX-28 on a horizontal arm: a 1 rad step of its goal unloaded (50 g at 50 mm, gravity off: its
    peak speed and rise time), then held horizontal against gravity with 0.3 kg at 100 mm (its static
    error)."""
    from symgait.sim import MX28Params

    params = MX28Params() if params is None else params
    t, q, w = _servo_on_arm(params, mass=0.05, length=0.05, gravity=0.0, goal=1.0, steps=1000, time_step=time_step)
    peak = float(w.max())
    expected = params.no_load_speed * (1 - params.viscous_friction / (params.back_emf_damping + params.viscous_friction))
    rise = float(t[np.argmax(q >= 0.9)] - t[np.argmax(q >= 0.1)]) if (q >= 0.9).any() else None
    checks = [Check("servo alone: speed", "peak speed of a 1 rad step, unloaded", peak, "rad/s",
                    f"within 10 % of the no-load speed {params.no_load_speed:.2f} rad/s (datasheet)",
                    abs(peak / params.no_load_speed - 1) <= 0.10,
                    {"rise_time_10_90_s": rise, "overshoot_rad": float(max(0.0, q.max() - 1.0)),
                     "expected_with_viscous_rad_s": expected})]
    mass, length = 0.3, 0.1
    _, q, _ = _servo_on_arm(params, mass=mass, length=length, gravity=9.81, goal=0.0, steps=3000, time_step=time_step)
    load = mass * 9.81 * length
    sag = abs(float(q[-1]))
    # Held against gravity the gears' friction at rest helps the motor (holding_stiffness).
    predicted = load / params.holding_stiffness + params.backlash / 2
    tick = 2 * math.pi / params.encoder_counts
    checks.append(Check("servo alone: stiffness", f"static error holding {load:.3f} N m", math.degrees(sag), "deg",
                        f"within one encoder tick of load / holding stiffness + half the backlash = "
                        f"{math.degrees(predicted):.2f} deg (the duty gain: full duty at "
                        f"{math.degrees(params.full_duty_error_per_p / params.p_gain):.1f} deg)",
                        abs(sag - predicted) <= tick + 1e-9,
                        {"predicted_deg": math.degrees(predicted),
                         "without_gear_friction_deg": math.degrees(load / params.stiffness + params.backlash / 2),
                         "output_stall_torque_nm": params.output_torque(0.0),
                         "datasheet_stall_torque_nm": params.stall_torque}))
    return checks


def envelope(results) -> Check:
    """No step of the episodes beyond the torque-speed line."""
    worst = max((r.envelope_fraction for r in results), default=0.0)
    return Check("envelope", "largest share of physics steps beyond the torque-speed line", worst, "",
                 "0 in every episode", worst == 0.0, {"episodes": len(results)})


def run_checks(*, episodes=10, duration=30.0) -> list[Check]:
    """Every check, in the order of the module docstring."""
    checks, episodes_run = [], []
    stance, result = one_leg_stance()
    checks.append(stance)
    episodes_run.append(result)
    for x_move in (10.0, 20.0):
        check, results = factory_gait(x_move, episodes=episodes, duration=duration)
        checks.append(check)
        episodes_run += results
    check, results = no_scooting(episodes=episodes, duration=duration)
    checks.append(check)
    episodes_run += results
    checks += servo_alone()
    checks.append(envelope(episodes_run))
    return checks

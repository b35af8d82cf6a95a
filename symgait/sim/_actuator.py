"""The MX-28 servo as a motor: a DC motor with back-EMF behind the firmware's position controller.

Per joint, every physics step (the servo's own loop, faster than the host's 8 ms writes)::

    q_meas = encoder(q)                                   12-bit absolute encoder on the output
    e      = deadband(q_goal - q_meas, backlash / 2)      the play of the gear train
    u      = clip(Kp_eff * e, -1, 1)                      P-only position loop -> PWM duty, saturating
    tau    = strength * tau_stall * (u - omega / omega_0) - b * omega - tau_c * sat(omega / omega_s)

so the torque at the speed the servo measures is never above the motor's torque-speed line
``tau_stall (1 - |omega| / omega_0)`` when driving (by construction: |u| <= 1), and a motor driven
backwards brakes with more, as a DC motor does. The motor's rotor, geared 193:1, adds its reflected
inertia (``armature``) to every joint.

The gear train (model ``mx28-motor/3``): its friction grows with the torque it carries. BAM's model m6,
identified on the MX-64 (the MX-28's sibling), gives the friction the gears can give at each step as
``(mu + mu_low exp(-(|omega| / omega_st)^alpha)) |tau_motor|``; it is DART's joint Coulomb friction, set
before every step, which DART solves with the contacts as a constraint: a joint does not move until the
net torque exceeds it. Driving, it takes a third to a half of the motor's torque; held against a load, it
helps the motor. So a geared servo lifts less than it holds, as the real one does, and the motor behind
the gears is stronger than the datasheet's line (``motor_torque_factor``, BAM's m6 over its lossless m1):
the servo lifts 2.1 N m (84 % of the datasheet's 2.5; BAM's lossless fit of the MX-64 gives 82 % of its
datasheet's) and holds 6.3 N m. Without it (``mx28-motor/2``) a stance hip and ankle roll sagged 9 and 6 deg
in single support and the factory gait's soles rose 8-10 mm of its 40; with it they rise 23-25 mm.

Why DART FORCE actuators and not SERVO: a SERVO joint is a velocity constraint whose force is capped
by a constant, so its torque limit cannot fall with speed (that model gave 2.5 N m at any speed, and
evolution exploited it: 14 W from a 3.6 W servo). Here the whole law is a plain joint force.

Why the speed terms are in the law and not DART's joint damping (model ``mx28-motor/2``; ``/1`` had them
as DART's implicit damping): DART integrates joint damping implicitly with the velocity a joint would
reach *before* its contacts act, so a joint held still by the ground (a stance ankle) is damped as if it
moved, and that phantom torque cancels most of its servo's. Measured on ``/1``: with the body shifted over
one foot, the ankle roll servos pushed 0.78 N m while the ground took 0.15 N m about the ankle; the
difference grew in proportion to the damping, and the robot could neither stand on one leg nor lift a foot
in its factory gait. Explicit, the terms act only when the joint moves; the rotor's reflected inertia,
which the servo has anyway (``armature``), keeps the explicit terms stable at the 1 ms step on the lightest
links (0.44 N m s/rad on 1e-4 kg m^2 alone would not be). DART 6 has no joint armature, so it is added to
the child link's inertia about the joint axis (``add_armature``): the one difference, that it also counts
when the link turns with its parent, adds about 10 % to the robot's inertia about its feet.

The law is one vectorised numpy expression over the whole skeleton per step (per-joint Python
calls would double a step's cost), and the same law compiled (``_servo.c`` through ``_kernel``), which
``bind`` uses unless the fidelity is "reference": on 26-vectors numpy's per-call overhead is the cost,
a quarter of it. ``MX28Params.v1()`` is the model ``mx28-motor/1`` (runs scored by it re-simulate under
it); ``VelocityServos`` keeps the model before it (``actuator="velocity-servo"``).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import asdict, dataclass, field

import dartpy as dart
import numpy as np

_clip = np._core.umath.clip if hasattr(np, "_core") else np.core.umath.clip  # the ufunc itself

from ._kernel import ServoState, servo_functions, stepper_function
from ._params import check_numbers, sources
from .versions import MX28_V1_MODEL, MX28_V2_MODEL

__all__ = ["MX28Params", "MX28Actuators", "VelocityServos", "ACTUATOR_MODELS", "make_actuators", "add_armature",
           "LOAD_FRICTION_JOINTS"]

LOAD_FRICTION_JOINTS = ("legs", "all", "none")


def _src(text: str):
    return field(metadata={"source": text})


@dataclass(frozen=True)
class MX28Params:
    """The MX-28 as the DARwIn-OP drives it; each figure with its source (``MX28Params.sources()``).

    ROBOTIS e-manual = the MX-28 page of emanual.robotis.com (Protocol 1.0 control table); BAM = the
    identification of Dynamixel MX servos by Duclusaud and Passault ("Extended friction models for the
    physics simulation of servo actuators", 2024; its repository github.com/Rhoban/bam, actuators and
    params/); Webots = the DARwIn-OP model of Webots (projects/robots/robotis/darwin-op, Darwin-op.proto).
    """

    supply_voltage: float = field(default=12.0, metadata={
        "source": "the DARwIn-OP's servo supply: its 12 V adapter, or its 3-cell LiPo (11.1 V nominal, "
                  "12.6 V charged); the e-manual's stall torque and no-load speed below are at 12 V. "
                  "Recorded for the reader: the two figures below carry it"})
    stall_torque: float = field(default=2.5, metadata={
        "source": "ROBOTIS e-manual, MX-28 specifications: stall torque 2.5 N m at 12 V, 1.4 A "
                  "(2.3 N m at 11.1 V)"})
    no_load_speed: float = field(default=55 * 2 * math.pi / 60, metadata={
        "source": "ROBOTIS e-manual, MX-28 specifications: no-load speed 55 rpm at 12 V (5.76 rad/s; 50 rpm "
                  "at 11.1 V)"})
    p_gain: float = field(default=32.0, metadata={
        "source": "ROBOTIS e-manual, control table address 28 (P gain) default 32; the DARwIn-OP "
                  "framework's JointData leaves it at that default (I and D gains 0)"})
    full_duty_error_per_p: float = field(default=0.9625 / 0.158, metadata={
        "source": "BAM, bam/dynamixel/actuator.py (MXActuator): on MX servos the firmware's duty is "
                  "0.158 x P gain x error (rad), measured with an oscilloscope, and saturates at 0.9625 "
                  "duty; so full duty at 0.9625 / (0.158 P) rad, 0.190 rad (10.9 deg) at P = 32 (the MX-28 "
                  "runs the same MX firmware and P gain table). Model mx28-motor/1 assumed 9.4 deg, from "
                  "an AX-era compliance slope"})
    armature: float = field(default=0.003, metadata={
        "source": "reflected rotor inertia (kg m^2), an estimate: BAM identified 0.0017 (XL-330), 0.012 "
                  "(MX-64) and 0.027 (MX-106) on its pendulum bench (params/*/m1.json); the MX-28's "
                  "coreless motor geared 193:1 lies between (a 17 mm coreless rotor of about 0.85 g cm^2 "
                  "gives 0.0032). Model mx28-motor/1 had none"})
    viscous_friction: float = field(default=0.002, metadata={
        "source": "Webots DARwIn-OP motor dampingConstant 0.002 N m s/rad"})
    coulomb_friction: float = field(default=0.025, metadata={
        "source": "Webots DARwIn-OP motor staticFriction 0.025 N m"})
    friction_smoothing: float = field(default=0.01, metadata={
        "source": "modelling choice: below 0.01 rad/s the Coulomb term is linear in speed, so it "
                  "neither chatters at rest nor injects energy"})
    backlash: float = field(default=math.radians(20 / 60), metadata={
        "source": "ROBOTIS e-manual, MX-28 specifications: backlash 20 arcmin (0.33 deg); modelled as "
                  "a dead band of half of it on the position error"})
    encoder_counts: int = field(default=4096, metadata={
        "source": "ROBOTIS e-manual: 12-bit absolute encoder, 4096 counts per turn (0.088 deg)"})
    motor_torque_factor: float = field(default=0.6914 / 0.4108, metadata={
        "source": "BAM, params/mx64/m6.json against m1.json: kt / R 1.6017 / 2.3164 = 0.6914 N m/V with its "
                  "gear train's load-dependent friction (m6) against 1.6225 / 3.9494 = 0.4108 without (m1), "
                  "fitted on the same recordings: modelled with the gears' losses, the motor behind them must "
                  "be 1.68 times as strong to give the same output. Assumption: the MX-28's gear train loses "
                  "as the MX-64's does, so the motor's line (stall torque and back-EMF slope; its no-load "
                  "speed stays) is the datasheet's times 1.68 wherever the load friction acts. Model "
                  "mx28-motor/2: 1, no load friction"})
    load_friction: float = field(default=0.3115, metadata={
        "source": "BAM, params/mx64/m6.json: load_friction_motor 0.3115, the gear train's friction per N m "
                  "of motor torque at any speed (its external-load coefficient there is 2e-8: none)"})
    load_friction_stribeck: float = field(default=0.1877, metadata={
        "source": "BAM, params/mx64/m6.json: load_friction_motor_stribeck 0.1877, the part of it that acts "
                  "at low speed (times exp(-(|omega| / stribeck_speed)^stribeck_exponent))"})
    stribeck_speed: float = field(default=2.575, metadata={
        "source": "BAM, params/mx64/m6.json: dtheta_stribeck 2.575 rad/s"})
    stribeck_exponent: float = field(default=0.841, metadata={
        "source": "BAM, params/mx64/m6.json: alpha 0.841"})
    load_friction_joints: str = field(default="legs", metadata={
        "source": "modelling choice: the load friction on the 12 leg joints ('legs'), every joint ('all') or "
                  "none ('none', model mx28-motor/2). It is proportional to the motor's torque: the arms and "
                  "head carry under 0.2 N m, where it moves a joint by under 0.3 deg, and each joint it acts "
                  "on is a DART friction constraint costing about 3 % of a physics step (measured)"})
    implicit_damping: bool = field(default=False, metadata={
        "source": "modelling choice: the back-EMF and viscous terms as DART's implicit joint damping "
                  "(True, model mx28-motor/1) or in the law (False); see the module docstring"})

    def __post_init__(self):
        check_numbers(self, positive=("supply_voltage", "stall_torque", "no_load_speed", "p_gain",
                                      "full_duty_error_per_p", "friction_smoothing", "motor_torque_factor",
                                      "stribeck_speed", "stribeck_exponent"),
                      nonnegative=("viscous_friction", "coulomb_friction", "backlash", "encoder_counts",
                                   "armature", "load_friction", "load_friction_stribeck"),
                      whole=("encoder_counts",), flags=("implicit_damping",),
                      choices={"load_friction_joints": LOAD_FRICTION_JOINTS})
        if not self.implicit_damping and self.armature <= 0:
            raise ValueError("MX28Params.armature must be > 0 with the damping in the law (the explicit "
                             "speed terms need the rotor's inertia to be stable); give armature > 0")

    @classmethod
    def v1(cls, **changes) -> "MX28Params":
        """The parameters of model mx28-motor/1 (11.1 V, full duty at 9.4 deg, no armature, DART damping)."""
        base = dict(supply_voltage=11.1, stall_torque=2.3, no_load_speed=50 * 2 * math.pi / 60,
                    full_duty_error_per_p=1024 * math.radians(18.8 / 64), armature=0.0, implicit_damping=True,
                    motor_torque_factor=1.0, load_friction_joints="none")
        base.update(changes)
        return cls(**base)

    @classmethod
    def v2(cls, **changes) -> "MX28Params":
        """The parameters of model mx28-motor/2 (no load-dependent gear friction, the datasheet's motor)."""
        base = dict(motor_torque_factor=1.0, load_friction_joints="none")
        base.update(changes)
        return cls(**base)

    @classmethod
    def for_model(cls, version: str, **changes) -> "MX28Params":
        """The parameters of an MX-28 model version (``symgait.sim.versions``); the current one's for any
        other name. A table saved by an older model lacks the fields added since: its own defaults fill them."""
        make = {MX28_V1_MODEL: cls.v1, MX28_V2_MODEL: cls.v2}.get(version, cls)
        return make(**changes)

    @property
    def load_friction_on(self) -> bool:
        return self.load_friction_joints != "none"

    @property
    def motor_stall_torque(self) -> float:
        """N m: the motor's stall torque behind the gears (the datasheet's where no load friction acts)."""
        return self.stall_torque * (self.motor_torque_factor if self.load_friction_on else 1.0)

    @property
    def position_gain(self) -> float:
        """Kp_eff (1/rad): duty per radian of position error."""
        return self.p_gain / self.full_duty_error_per_p

    @property
    def stiffness(self) -> float:
        """N m/rad near the goal: the motor's torque per radian of error."""
        return self.motor_stall_torque * self.position_gain

    @property
    def holding_stiffness(self) -> float:
        """N m/rad a joint holds a static load with, the gears' friction at rest helping the motor (1 N m
        sags 1 / holding_stiffness rad; the stiffness where no load friction acts)."""
        help_ = self.load_friction + self.load_friction_stribeck if self.load_friction_on else 0.0
        return self.stiffness * (1.0 + help_)

    def output_torque(self, omega: float, duty: float = 1.0) -> float:
        """N m the servo gives at its output, driving at speed omega >= 0 with this duty: the motor's
        torque less the gears' load friction, viscous and Coulomb friction (at full duty and omega 0,
        the stall torque the servo lifts a load with)."""
        motor = self.motor_stall_torque * (duty - omega / self.no_load_speed)
        low = math.exp(-((omega / self.stribeck_speed) ** self.stribeck_exponent))
        loss = (self.load_friction + self.load_friction_stribeck * low) if self.load_friction_on else 0.0
        return motor * (1.0 - loss) - self.viscous_friction * omega - self.coulomb_friction * min(
            1.0, omega / self.friction_smoothing)

    @property
    def back_emf_damping(self) -> float:
        """N m s/rad: the slope of the motor's torque-speed line."""
        return self.motor_stall_torque / self.no_load_speed

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def sources(cls) -> dict:
        return sources(cls)


class MX28Actuators:
    """The servo law above for the 20 joints of a skeleton (or any list of DOFs, for tests).

    ``strength`` scales each joint's stall torque (randomised worlds); ``coulomb_scale`` its Coulomb
    friction. The last torque written is ``force`` (26-vector, N m: the duty and Coulomb terms, and the
    speed terms at the step's start speed unless they are DART's damping) and ``duty`` the duty of every
    joint. The armature is added to the skeleton's links here, once.
    """

    name = "mx28"

    def __init__(self, skeleton, dofs, params: MX28Params, *, strength=1.0, coulomb_scale=1.0, compiled=True,
                 load_friction_dofs=None):
        self._skeleton = skeleton
        self._compiled = compiled
        n = skeleton.getNumDofs()
        self.dofs = np.asarray(dofs, dtype=np.intp)
        self.params = params
        stall = np.zeros(n)
        stall[self.dofs] = params.motor_stall_torque * np.broadcast_to(np.asarray(strength, dtype=float),
                                                                       self.dofs.shape)
        self._stall = stall
        self.stall = stall              # per DOF (N m): each servo's own torque-speed line
        self.no_load_speed = params.no_load_speed
        self.force = np.zeros(n)
        self._error, self._band, self._friction = np.zeros(n), np.zeros(n), np.zeros(n)
        self._gain = np.zeros(n)
        self._gain[self.dofs] = params.position_gain
        self._half_play = 0.5 * params.backlash
        counts = int(params.encoder_counts)
        self._res = 2 * math.pi / counts if counts else 0.0
        self._inv_res = 1.0 / self._res if counts else 0.0
        coulomb = np.zeros(n)
        coulomb[self.dofs] = params.coulomb_friction * np.broadcast_to(
            np.asarray(coulomb_scale, dtype=float), self.dofs.shape)
        self._coulomb = coulomb
        self._inv_omega_s = 1.0 / params.friction_smoothing
        # The speed terms: the back-EMF slope and the gears' viscous friction. In the law (explicit, at
        # the step's start speed) or, for model mx28-motor/1, DART's implicit joint damping (``damping``,
        # with the step's end velocity, the one DART integrates the position with).
        speed_terms = np.zeros(n)
        speed_terms[self.dofs] = stall[self.dofs] / params.no_load_speed + params.viscous_friction
        self.explicit = not params.implicit_damping
        self.damping = np.zeros(n) if self.explicit else speed_terms
        self._law_damping = speed_terms if self.explicit else np.zeros(n)
        self._speed_force = np.zeros(n)
        self.omega = np.zeros(n)     # the velocities the law read last
        self._goal = np.zeros(n)
        self._omega = np.zeros(n)    # the velocities the compiled law reads
        self.duty = self._error      # the duty of every joint after apply() (a view, reused)
        # The gears' load friction (a DART joint friction constraint, set before every step from the
        # motor's torque): on load_friction_dofs (default: every servo DOF) unless the model has none.
        chosen = self.dofs if load_friction_dofs is None else np.asarray(load_friction_dofs, dtype=np.intp)
        self.friction_dofs = chosen if params.load_friction_on else np.zeros(0, dtype=np.intp)
        self._load_friction, self._load_friction_low = np.zeros(n), np.zeros(n)
        self._load_friction[self.friction_dofs] = params.load_friction
        self._load_friction_low[self.friction_dofs] = params.load_friction_stribeck
        self._inv_stribeck_speed = 1.0 / params.stribeck_speed
        self._stribeck_exponent = params.stribeck_exponent
        self.budget = np.zeros(n)       # N m: the friction the gears can give this step, per DOF
        self._friction_setters = [(skeleton.getDof(i).setCoulombFriction, i) for i in self.friction_dofs.tolist()]
        for i in self.dofs:
            dof = skeleton.getDof(int(i))
            joint = _joint_of_dof(skeleton, int(i))
            joint.setActuatorType(dart.dynamics.ActuatorType.FORCE)
            joint.setForceLowerLimit(0, -np.inf)
            joint.setForceUpperLimit(0, np.inf)
            dof.setDampingCoefficient(float(self.damping[i]))
            dof.setCoulombFriction(0.0)
            add_armature(joint, params.armature)

    def set_goal(self, goal: np.ndarray) -> None:
        """Goal positions as a skeleton-order vector (entries off ``dofs`` are ignored)."""
        np.copyto(self._goal, goal)   # into the buffer the compiled law reads

    def measured(self, q: np.ndarray) -> np.ndarray:
        """What the encoder reads for positions q."""
        if not self._res:
            return q
        return np.rint(q * self._inv_res) * self._res

    def apply(self, q: np.ndarray) -> None:
        """Write this physics step's joint forces for positions q (call before every ``world.step()``)."""
        # In place, with the clip ufunc rather than np.clip's Python wrapper: on 26-vectors the call
        # overhead is the cost, and this runs every physics step. Same arithmetic, same order.
        omega = self._skeleton.getVelocities()
        error, band, force, friction = self._error, self._band, self.force, self._friction
        if self._res:
            np.multiply(q, self._inv_res, out=error)
            np.rint(error, out=error)
            error *= self._res
            np.subtract(self._goal, error, out=error)
        else:
            np.subtract(self._goal, q, out=error)
        _clip(error, -self._half_play, self._half_play, out=band)   # the dead band of the play
        error -= band
        error *= self._gain
        _clip(error, -1.0, 1.0, out=error)                           # the duty
        np.multiply(self._stall, error, out=force)
        np.multiply(omega, self._inv_omega_s, out=friction)
        _clip(friction, -1.0, 1.0, out=friction)
        friction *= self._coulomb
        force -= friction
        np.multiply(self._law_damping, omega, out=self._speed_force)
        force -= self._speed_force
        self.omega = omega
        self._skeleton.setForces(force)
        if len(self.friction_dofs):
            self._load_budget(omega)
            self._set_friction()

    def _load_budget(self, omega) -> None:
        """BAM's load friction: (mu + mu_low exp(-(|omega| / omega_s)^alpha)) |motor torque|, in Python
        floats (libm's exp and pow, as the compiled law calls them: the same bits)."""
        stall, duty, budget, omega0 = self._stall, self.duty, self.budget, self.no_load_speed
        inv_speed, alpha = self._inv_stribeck_speed, self._stribeck_exponent
        for j in self.friction_dofs.tolist():
            w = float(omega[j])
            low = math.exp(-((abs(w) * inv_speed) ** alpha))
            budget[j] = (self._load_friction[j] + self._load_friction_low[j] * low) * abs(
                stall[j] * (float(duty[j]) - w / omega0))

    def _set_friction(self) -> None:
        budget = self.budget.tolist()   # once per physics step: plain floats, no index array
        for set_friction, j in self._friction_setters:
            set_friction(budget[j])

    def after_step(self) -> None:
        pass

    def bind(self, q_log: np.ndarray, force_log: np.ndarray, duty_log: np.ndarray, dt: float):
        """The law on an episode's logs of one control period: ``(before, after, period)``.

        ``before(i)`` writes physics step i's forces from the positions in ``q_log[i]`` (call it
        before ``world.step()``); ``after(i)`` (None when ``before`` does it) logs the step's forces
        and duties in row i; ``period()``, once the period's positions are logged, gives its work
        (J), largest power (W dt), steps at full duty and steps beyond the torque-speed line. The
        compiled law (``_kernel``) where it is built and ``compiled`` is set (``WorldConfig.fidelity``
        "fast"), else ``apply`` and numpy: the same numbers, bit for bit.
        """
        functions = servo_functions() if self._compiled else None
        if functions is None:
            return _python_rows(self, q_log, force_log, duty_log, dt)
        apply_row, _ = functions
        pointer, period = self._compiled_state(q_log, force_log, duty_log, dt)
        omega = self._omega
        velocities, set_forces, force = self._skeleton.getVelocities, self._skeleton.setForces, self.force

        set_friction = self._set_friction if len(self.friction_dofs) else None

        def before(i, _keep=period):   # the period closure keeps the state's buffers alive
            omega[:] = velocities()
            apply_row(pointer, i)
            set_forces(force)
            if set_friction is not None:
                set_friction()
        return before, None, period

    def stepper(self, q_log: np.ndarray, force_log: np.ndarray, duty_log: np.ndarray, dt: float, *, step,
                sample=None, sample_mask=None):
        """The physics steps of a control period: ``(run, period)``.

        ``run(i0, i1, pre)`` makes steps i0 .. i1 - 1 of the period: each logs the positions in
        ``q_log[i]``, writes the law's forces, calls ``pre()`` (unless None), ``step()``, and
        ``sample()`` where ``sample_mask[i]``. ``period`` is ``bind``'s. The compiled stepper
        (``_stepper.c``) where it is built and the law is compiled, else a Python loop over ``bind``:
        the same calls in the same order, so the same numbers.
        """
        mask = _sample_mask(sample_mask, force_log.shape[0])
        run_c = stepper_function() if self._compiled else None
        if run_c is None:
            return _python_stepper(self.bind(q_log, force_log, duty_log, dt), self._skeleton.getPositions,
                                   q_log, step, sample, mask)
        pointer, period = self._compiled_state(q_log, force_log, duty_log, dt)
        skeleton, force = self._skeleton, self.force
        if len(self.friction_dofs):      # the law wrote the budget: the gears' friction before the step
            set_friction, world_step = self._set_friction, step

            def step():
                set_friction()
                world_step()
        args = (skeleton.getPositions, skeleton.getVelocities, skeleton.setForces, force, step)
        sample, mask_pointer = (None, None) if sample is None else (sample, mask.ctypes.data)

        def run(i0, i1, pre=None, _keep=(period, mask)):
            run_c(pointer, i0, i1, *args, pre, sample, mask_pointer)
        return run, period

    def _compiled_state(self, q_log, force_log, duty_log, dt):
        """The compiled law's state on these logs: (its address, the period function keeping it)."""
        _, period_function = servo_functions()
        for log in (q_log, force_log, duty_log):
            if log.dtype != np.float64 or not log.flags.c_contiguous or log.shape[-1] != self.force.size:
                raise ValueError("the servo law's logs must be C-contiguous float64 rows of every DOF")
        omega, scratch, out = self._omega, np.zeros_like(force_log), np.zeros(4)
        omega_log = np.zeros_like(force_log)
        state = ServoState(
            n=self.force.size, goal=self._goal.ctypes.data, omega=omega.ctypes.data,
            stall=self._stall.ctypes.data, gain=self._gain.ctypes.data, coulomb=self._coulomb.ctypes.data,
            half_play=self._half_play, res=self._res, inv_res=self._inv_res, inv_omega_s=self._inv_omega_s,
            force=self.force.ctypes.data, duty=self.duty.ctypes.data, q_log=q_log.ctypes.data,
            force_log=force_log.ctypes.data, duty_log=duty_log.ctypes.data, damping=self.damping.ctypes.data,
            no_load_speed=self.no_load_speed, scratch=scratch.ctypes.data,
            law_damping=self._law_damping.ctypes.data, omega_log=omega_log.ctypes.data,
            law_speed=int(self.explicit), load_friction=self._load_friction.ctypes.data,
            load_friction_low=self._load_friction_low.ctypes.data, budget=self.budget.ctypes.data,
            inv_stribeck_speed=self._inv_stribeck_speed, stribeck_exponent=self._stribeck_exponent,
            load_on=int(len(self.friction_dofs) > 0))
        keep = (state, omega, scratch, omega_log, q_log, force_log, duty_log)   # the state holds their addresses
        pointer, out_pointer, steps = ctypes.addressof(state), out.ctypes.data, force_log.shape[0]

        def period(_keep=keep):
            period_function(pointer, steps, dt, out_pointer)
            work, peak, saturated, outside = out.tolist()
            return work, peak, int(saturated), int(outside)
        return pointer, period


def _sample_mask(sample_mask, steps: int) -> np.ndarray:
    """One byte per physics step of the period (all 0 for None): what the compiled stepper reads."""
    mask = np.zeros(steps, dtype=np.uint8) if sample_mask is None else np.ascontiguousarray(sample_mask,
                                                                                            dtype=np.uint8)
    if mask.shape != (steps,):
        raise ValueError(f"sample_mask needs one entry per physics step of the period ({steps}), "
                         f"got shape {mask.shape}")
    return mask


def _python_stepper(bound, positions, q_log, step, sample, mask):
    before, after, period = bound

    def run(i0, i1, pre=None):
        for i in range(i0, i1):
            q_log[i] = positions()
            before(i)
            if pre is not None:
                pre()
            step()
            if after is not None:
                after(i)
            if sample is not None and mask[i]:
                sample()
    return run, period


def _python_rows(actuators, q_log, force_log, duty_log, dt):
    apply, after_step = actuators.apply, actuators.after_step
    damping, stall, omega0 = actuators.damping, actuators.stall, actuators.no_load_speed
    law_speed = getattr(actuators, "explicit", False)
    omega_log = np.zeros_like(force_log) if law_speed else None

    def before(i):
        apply(q_log[i])
        if law_speed:
            omega_log[i] = actuators.omega

    def after(i):
        after_step()
        force_log[i] = actuators.force
        duty_log[i] = actuators.duty

    def period():
        # DART integrates q += dt * qdot, so |tau qdot| dt = |tau (q_after - q_before)|.
        dq = q_log[1:] - q_log[:-1]
        torque = force_log - damping * (dq / dt)
        power = torque * dq
        # Driving (tau omega > 0) beyond the servo's line |tau| <= stall (1 - |omega| / omega0) at the
        # speed the law read (the step's start speed; DART's end speed for its implicit damping); 2 % of
        # stall is left for the Coulomb term (explicit, at the start speed).
        # Driving: the torque along the speed the law read (a DC motor brakes with more), or along the
        # step's motion for DART's damping.
        omega = np.abs(omega_log) if law_speed else np.abs(dq) / dt
        driving = (torque * omega_log > 0) if law_speed else (power > 0)
        beyond = driving & (np.abs(torque) > stall * (1.02 - omega / omega0))
        return (float(np.abs(power).sum()), float(power.max()),
                int((np.abs(duty_log).max(axis=1) >= 1.0).sum()), int(beyond.any(axis=1).sum()))
    return before, after, period


def add_armature(joint, armature: float) -> None:
    """The rotor's reflected inertia on a one-DOF joint: added to its child link's inertia about the
    joint axis (DART 6 has no joint armature; the module docstring says what differs)."""
    if armature <= 0:
        return
    axis = np.asarray(joint.getAxis(), dtype=float)   # in the joint frame, the child link's frame here
    if not np.allclose(joint.getTransformFromChildBodyNode().rotation(), np.eye(3)):
        raise ValueError(f"joint {joint.getName()}: the armature needs the child link's frame at the joint")
    body = joint.getChildBodyNode()
    inertia = body.getInertia()
    inertia.setMoment(np.asarray(inertia.getMoment()) + armature * np.outer(axis, axis))
    body.setInertia(inertia)


def _joint_of_dof(skeleton, index: int):
    for k in range(skeleton.getNumJoints()):
        joint = skeleton.getJoint(k)
        if joint.getNumDofs() == 1 and joint.getIndexInSkeleton(0) == index:
            return joint
    raise ValueError(f"no one-DOF joint carries DOF {index}")


class VelocityServos:
    """The model before 15 December 2026: DART SERVO joints (a velocity constraint capped at a constant
    2.5 N m and 5.76 rad/s) under ``qdot_cmd = kp (q_goal - q)``; kept to re-simulate old runs."""

    name = "velocity-servo"

    def __init__(self, skeleton, dofs, *, kp: float, velocity_limit: float, effort: float, dt: float):
        n = skeleton.getNumDofs()
        self._skeleton = skeleton
        self.dofs = np.asarray(dofs, dtype=np.intp)
        self.kp = np.zeros(n)
        self.kp[self.dofs] = kp
        self._kp_goal = np.zeros(n)
        self._inv_dt = 1.0 / dt
        self.force = np.zeros(n)
        self.damping = np.zeros(n)
        self.duty = np.zeros(n)
        line = MX28Params()  # the envelope the old model is checked against
        self.stall = np.full(n, line.stall_torque)
        self.no_load_speed = line.no_load_speed
        for i in self.dofs:
            joint = _joint_of_dof(skeleton, int(i))
            joint.setActuatorType(dart.dynamics.ActuatorType.SERVO)
            joint.setForceLowerLimit(0, -effort)
            joint.setForceUpperLimit(0, effort)
            joint.setVelocityLowerLimit(0, -velocity_limit)
            joint.setVelocityUpperLimit(0, velocity_limit)

    def set_goal(self, goal: np.ndarray) -> None:
        self._kp_goal = self.kp * goal

    def measured(self, q: np.ndarray) -> np.ndarray:
        return q

    def apply(self, q: np.ndarray) -> None:
        # DART clips SERVO commands to the joints' velocity limits.
        self._skeleton.setCommands(self._kp_goal - self.kp * q)

    def after_step(self) -> None:
        self.force = self._skeleton.getJointConstraintImpulses() * self._inv_dt

    def bind(self, q_log, force_log, duty_log, dt):
        """As ``MX28Actuators.bind`` (the numpy law: this model is kept for old runs only)."""
        return _python_rows(self, q_log, force_log, duty_log, dt)

    def stepper(self, q_log, force_log, duty_log, dt, *, step, sample=None, sample_mask=None):
        """As ``MX28Actuators.stepper``, in Python."""
        mask = _sample_mask(sample_mask, force_log.shape[0])
        return _python_stepper(self.bind(q_log, force_log, duty_log, dt), self._skeleton.getPositions,
                               q_log, step, sample, mask)


ACTUATOR_MODELS = ("mx28", "velocity-servo")


def make_actuators(config, model, *, strength=1.0, coulomb_scale=1.0):
    """The actuator model a WorldConfig names, on a loaded RobotModel."""
    if config.actuator == "mx28":
        from symgait.robot import JOINT_NAMES, LEG_DOFS, SIDES, leg_joint

        legs = {leg_joint(dof, side) for dof in LEG_DOFS for side in SIDES}
        chosen = None if config.mx28.load_friction_joints == "all" else [
            dof for name, dof in zip(JOINT_NAMES, model.dof_of_joint) if name in legs]
        return MX28Actuators(model.skeleton, model.dof_of_joint, config.mx28, strength=strength,
                             coulomb_scale=coulomb_scale, compiled=config.fidelity != "reference",
                             load_friction_dofs=chosen)
    from symgait.robot import EFFORT

    return VelocityServos(model.skeleton, model.dof_of_joint, kp=config.kp,
                          velocity_limit=config.velocity_limit, effort=EFFORT, dt=config.time_step)

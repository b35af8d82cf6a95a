"""The observation vector, filled in ``symgait.sim.observation.SENSOR_NAMES`` order at the control rate.

Units and frames are those documented in ``symgait.sim.observation``. What the robot's own sensors give
(the inputs a controller may feed back) is modelled as the robot measures it, never the simulator's
truth (``SensorParams`` has the figures and their sources):

* gyro and accelerometer: the true rate / specific force plus a per-episode bias and white noise,
  then quantised as the CM-730 reads them (10 bits over +/-1600 deg/s and +/-4 g);
* roll and pitch: the robot has no attitude sensor, so they are the estimate of a complementary
  filter (gyro integrated, pulled towards the accelerometer's tilt with time constant ``tilt_tau``);
* foot loads, corner forces and the centre of pressure: the mean over the control period of the
  contact forces of ``force_samples`` of its physics steps, not one solver step (DART's
  instantaneous contact forces jump between sole corners);
* joint angles: the servos' 12-bit encoder readings.

``com_*`` and ``clear_*`` are the simulator's truth, for metrics and the fall rule only (no
controller input reads them). The true roll and pitch are kept as ``roll_true``/``pitch_true``.

Modelling choices of the force and geometry channels:

* accelerometer: specific force at the Webots accelerometer position on the torso, from the mean
  acceleration over the last control period (velocity difference / period): DART's stored body
  accelerations miss the contact impulses, and the real sensor is low-pass filtered anyway;
* foot forces: every ground contact's normal force ``|f . n|`` goes to the sole whose rectangle
  (within 5 mm in x, y and 8 mm in height) contains the contact point; the four corner forces split
  it by bilinear weights of the point's position on the sole; contacts of other bodies count for
  the centre of pressure only;
* centre of pressure: normal-force weighted mean of all contact points; ``cop_x/y`` is its horizontal
  offset from the CoM in the heading (torso yaw) frame, 0 without contact;
* heights (``com_z``, clearances) are vertical distances above the terrain at the same x, so they hold
  on slopes and courses; a clearance is the lowest of the sole's four corners.

``read`` runs at every control tick, so the per-foot and per-contact work is plain float
arithmetic: with a handful of contacts it is cheaper than numpy on 3-vectors.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import dartpy as dart
import numpy as np

from symgait.robot import JOINT_NAMES

from ._model import ACCELEROMETER_OFFSET
from ._params import check_numbers, sources
from .observation import N_SENSORS, SENSOR_GROUPS, sensor_index

_add_reduce = np.add.reduce   # ndarray.sum() without its Python wrapper (as costly as the sum)

__all__ = ["Sensors", "SensorParams", "neutral_observation", "GRAVITY"]

GRAVITY = 9.81
_XY_MARGIN = 0.005
_Z_MARGIN = 0.008

_ROLL, _GYRO, _ACC = sensor_index("roll"), sensor_index("gyro_x"), sensor_index("acc_x")
_LOAD, _FSR = sensor_index("load_l"), sensor_index("fsr_l_fl")   # load_l, load_r, then 2 x 4 corners
_COP, _COM, _CLEAR = sensor_index("cop_x"), sensor_index("com_x"), sensor_index("clear_l")
_Q0 = sensor_index("q_" + JOINT_NAMES[0])  # joint angles are the last 20 entries
# read() writes the entries before the joint angles in one slice, in this order.
if (_ROLL, _GYRO, _ACC, _LOAD, _FSR, _COP, _COM, _CLEAR, _Q0) != (0, 2, 5, 8, 10, 18, 20, 23, 25):
    raise ImportError("symgait.sim._sensing: read() assumes the SENSOR_NAMES order of roll .. clear_r")
_WORLD = dart.dynamics.Frame.World()
_NO_IMU = (math.nan,) * len(SENSOR_GROUPS["imu"])          # what an episode that reads none of them reads
_NO_FORCES = (math.nan,) * len(SENSOR_GROUPS["forces"])


@dataclass(frozen=True)
class SensorParams:
    """Noise, bias, resolution and filtering of the robot's sensors (``SensorParams.sources()``).

    Biases are drawn once per episode, uniformly in +/- the figure; noises are standard deviations
    of white noise per control tick. Zero turns a term off.
    """

    gyro_noise: float = field(default=0.01, metadata={
        "source": "rad/s: 0.6 deg/s rms, the white noise of a MEMS rate gyro of the CM-730's era "
                  "(about 0.03-0.05 deg/s/sqrt(Hz) over a 100-200 Hz band); below one count"})
    gyro_bias: float = field(default=0.03, metadata={
        "source": "rad/s: the framework averages the gyro at start-up (MotionManager calibration), "
                  "so what is left is about half a count (1.7 deg/s)"})
    gyro_range: float = field(default=27.925, metadata={
        "source": "rad/s: +/-1600 deg/s read as 10 bits (CM-730 control table, Webots lookupTable)"})
    acc_noise: float = field(default=0.03, metadata={
        "source": "m/s^2: 3 mg rms, a MEMS accelerometer's 200-400 ug/sqrt(Hz) over a 100 Hz band"})
    acc_bias: float = field(default=0.3, metadata={
        "source": "m/s^2: +/-30 mg, within the zero-g offset of consumer MEMS accelerometers (+/-40-60 mg)"})
    acc_range: float = field(default=39.24, metadata={
        "source": "m/s^2: +/-4 g read as 10 bits (CM-730 control table, Webots lookupTable)"})
    adc_bits: int = field(default=10, metadata={"source": "CM-730: gyro and accelerometer as 10-bit values"})
    tilt_tau: float = field(default=0.5, metadata={
        "source": "s: complementary-filter time constant, a modelling choice: long enough that walking "
                  "accelerations (0.5-1 m/s^2) tilt the estimate by under 0.05 rad, short enough that "
                  "a 0.03 rad/s gyro bias drifts it by 0.015 rad"})
    force_samples: int = field(default=4, metadata={
        "source": "physics steps of each control period whose contact forces are averaged, taken in "
                  "consecutive pairs spread over the period (4 of 8 at the 1 ms step: a 500 Hz FSR "
                  "reading). Pairs, because DART's contact forces alternate between successive steps: "
                  "every second step alone reads the weight 3 % light"})

    def __post_init__(self):
        check_numbers(self, positive=("gyro_range", "acc_range", "tilt_tau", "force_samples"),
                      nonnegative=tuple(f.name for f in fields(self)), whole=("adc_bits", "force_samples"))
        if self.force_samples % 2:
            raise ValueError(f"SensorParams.force_samples must be even (consecutive pairs of steps), "
                             f"got {self.force_samples!r}")

    def force_sample_mask(self, steps_per_control: int) -> tuple[bool, ...]:
        """Which physics steps of a control period sample the contact forces."""
        n = int(self.force_samples)
        if n > steps_per_control:
            raise ValueError(f"SensorParams.force_samples={n} is more than the {steps_per_control} physics "
                             "steps of a control period")
        block = steps_per_control // (n // 2)
        mask = [False] * steps_per_control
        for pair in range(n // 2):
            end = (pair + 1) * block
            mask[end - 1] = mask[end - 2] = True
        return tuple(mask)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def sources(cls) -> dict:
        return sources(cls)


def _quantiser(full_range: float, bits: int):
    if not bits:
        return None
    return 2 * full_range / (1 << int(bits))


def _counts(value: float, step: float, full_range: float) -> float:
    """``value`` read as a whole number of ``step`` within +/- ``full_range`` (np.rint's half-even)."""
    if not math.isfinite(value):
        return value if value != value else math.copysign(full_range, value)
    return max(-full_range, min(full_range, round(value / step) * step))


def neutral_observation() -> np.ndarray:
    """An observation of the robot standing still on both feet (used for the posture at t = 0)."""
    obs = np.zeros(N_SENSORS)
    obs[_ACC + 2] = GRAVITY
    obs[_LOAD] = obs[_LOAD + 1] = 0.5
    obs[_FSR:_FSR + 8] = 0.125
    obs[_COM + 2] = 0.2
    return obs


class _Foot:
    """A sole in its link frame, as floats: centre, half sizes with margin, bottom, corners."""

    def __init__(self, sole):
        self.cx, self.cy = (float(v) for v in sole.center)
        self.hx, self.hy = (float(v) for v in sole.half)
        self.reach_x, self.reach_y = self.hx + _XY_MARGIN, self.hy + _XY_MARGIN
        self.inv_x, self.inv_y = 0.5 / self.hx, 0.5 / self.hy
        self.z = float(sole.z)
        self.corners = [tuple(float(v) for v in c) for c in sole.corners]
        # Horizontal reach of the corners from the sole centre (any foot orientation).
        self.radius = math.hypot(self.hx, self.hy) + 1e-6


class Sensors:
    """Reads one observation from a world; keeps the state the filters, the metrics and checks need.

    ``start(rng)`` draws the episode's sensor biases; ``sample_forces()`` runs after the physics
    steps of ``SensorParams.force_sample_mask``; ``read(obs)`` at every control tick.
    """

    def __init__(self, model, world, terrain, *, control_period: float, params: SensorParams | None = None,
                 encoder=None):
        # None: the simulator's truth (the model of runs before 15 December 2026).
        self._ideal = params is None
        self.params = params = params or SensorParams(gyro_noise=0.0, gyro_bias=0.0, acc_noise=0.0,
                                                      acc_bias=0.0, adc_bits=0)
        self._skeleton = model.skeleton
        self._world = world
        self._height = terrain.height_at
        self._planar = terrain.plane_under
        self._torso = model.torso
        self._feet = (model.feet["l"], model.feet["r"])
        self._soles = (_Foot(model.soles["l"]), _Foot(model.soles["r"]))
        # Sole rectangles (both soles have one size) in u, v coordinates, widened by the margin.
        sole = self._soles[0]
        self._u_lo, self._u_hi = -_XY_MARGIN * sole.inv_x, 1.0 + _XY_MARGIN * sole.inv_x
        self._v_lo, self._v_hi = -_XY_MARGIN * sole.inv_y, 1.0 + _XY_MARGIN * sole.inv_y
        self._dofs = model.dof_of_joint
        self._encoder = encoder
        self._period = control_period
        self._rate = 1.0 / control_period
        self._inv_weight = 1.0 / (model.mass * GRAVITY)
        self._gyro_q = _quantiser(params.gyro_range, params.adc_bits)
        self._acc_q = _quantiser(params.acc_range, params.adc_bits)
        self._imu_steps = (self._gyro_q,) * 3 + (self._acc_q,) * 3
        self._imu_ranges = (params.gyro_range,) * 3 + (params.acc_range,) * 3
        self._alpha = params.tilt_tau / (params.tilt_tau + control_period)
        self._v_imu = (0.0, 0.0, 0.0)
        self._rng = None
        self._bias = [0.0] * 6       # gyro x, y, z then accelerometer x, y, z, as floats
        self._noise_sd = None
        self._tilt = None            # (roll, pitch) estimate
        self._points = []            # the period's contacts: (x, y, z, normal force)
        self._samples = 0
        self._imu_on = self.forces_on = self._joints_on = True   # the groups measured (see start)
        self.com_start = np.zeros(3)
        self._com_start = (0.0, 0.0, 0.0)
        # Latest values the episode runner and the tests read besides the observation.
        self.com = np.zeros(3)
        self.yaw = 0.0
        self.tilt = 0.0
        self.roll_true = self.pitch_true = 0.0
        self.torso_position = (0.0, 0.0, 0.0)
        self.sole_centers = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        self.force_total = 0.0
        self.state_sum = 0.0
        self.speed = 0.0
        self.contacts = []  # (point, normal force, foot: 0 left, 1 right, -1 another body), last period

    def start(self, rng: np.random.Generator | None = None, groups=None) -> None:
        """Call once the robot is placed: start CoM, accelerometer reference, the episode's biases.

        groups: the ``SENSOR_GROUPS`` to measure (None: all); the others read NaN and cost nothing
        (no contact sampling, no IMU noise drawn: the biases are drawn whatever the groups).
        """
        groups = frozenset(SENSOR_GROUPS) if groups is None else frozenset(groups)
        self._imu_on, self.forces_on, self._joints_on = ("imu" in groups, "forces" in groups,
                                                         "joints" in groups)
        self.com_start = np.array(self._skeleton.getCOM())
        self._com_start = tuple(self.com_start.tolist())
        self._v_imu = tuple(self._torso.getLinearVelocity(ACCELEROMETER_OFFSET).tolist())
        self._rng = rng
        p = self.params
        if rng is not None:
            self._bias = (rng.uniform(-1.0, 1.0, 6) * np.array([p.gyro_bias] * 3 + [p.acc_bias] * 3)).tolist()
        else:
            self._bias = [0.0] * 6
        self._noise_sd = ((p.gyro_noise,) * 3 + (p.acc_noise,) * 3) if (p.gyro_noise or p.acc_noise) else None
        self._tilt = None
        self._points = []
        self._samples = 0

    def _imu(self, true_values):
        """Gyro and accelerometer as the CM-730 reads them: bias, noise, 10-bit counts."""
        # Float arithmetic on six values, in numpy's order (value + bias, + noise * sd, counts):
        # numpy's per-call overhead on 6-vectors was a sixth of an observation's cost.
        values = [v + b for v, b in zip(true_values, self._bias)]
        if self._noise_sd is not None and self._rng is not None:
            values = [v + z * sd for v, z, sd in zip(values, self._rng.standard_normal(6).tolist(),
                                                      self._noise_sd)]
        if self._gyro_q:
            # _counts inlined for finite values: six calls of it were a third of _imu's cost.
            counts = []
            append, isfinite = counts.append, math.isfinite
            for v, step, full in zip(values, self._imu_steps, self._imu_ranges):
                if isfinite(v):
                    v = round(v / step) * step
                    v = v if v < full else full          # min(full, v)
                    append(v if v > -full else -full)    # max(-full, v)
                else:
                    append(_counts(v, step, full))
            return counts
        return values

    def _estimate_tilt(self, gx, gy, gz, ax, ay, az):
        """Complementary filter: the gyro's Euler rates, corrected towards the accelerometer's tilt."""
        acc_roll = math.atan2(ay, az)
        acc_pitch = math.atan2(-ax, math.sqrt(ay * ay + az * az))
        if self._tilt is None:
            self._tilt = (acc_roll, acc_pitch)
            return self._tilt
        roll, pitch = self._tilt
        sr, cr = math.sin(roll), math.cos(roll)
        roll_rate = gx + math.tan(pitch) * (sr * gy + cr * gz)
        pitch_rate = cr * gy - sr * gz
        a, dt = self._alpha, self._period
        self._tilt = (a * (roll + roll_rate * dt) + (1 - a) * acc_roll,
                      a * (pitch + pitch_rate * dt) + (1 - a) * acc_pitch)
        return self._tilt

    def read(self, obs: np.ndarray) -> np.ndarray:
        """Fill ``obs`` (length N_SENSORS) from the current world state and return it."""
        skeleton, torso = self._skeleton, self._torso
        # getTransform() (world by default) is 3x cheaper than getWorldTransform() in dartpy.
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = torso.getTransform().matrix().tolist()
        self.torso_position = (px, py, pz)
        # ZYX Euler angles (yaw, pitch, roll) of the torso.
        yaw = math.atan2(r10, r00)
        self.yaw = yaw
        self.tilt = math.acos(max(-1.0, min(1.0, r22)))
        self.roll_true = math.atan2(r21, r22)
        self.pitch_true = math.asin(max(-1.0, min(1.0, -r20)))
        if self._imu_on:
            wx, wy, wz = torso.getAngularVelocity().tolist()
            # The frames spelt out (they are the defaults): dartpy resolves this overload in 3.5 us,
            # the one-argument call in 6.
            vx, vy, vz = torso.getLinearVelocity(ACCELEROMETER_OFFSET, _WORLD, _WORLD).tolist()
            ux, uy, uz = self._v_imu
            self._v_imu = (vx, vy, vz)
            rate = self._rate
            ax, ay, az = (vx - ux) * rate, (vy - uy) * rate, (vz - uz) * rate + GRAVITY
            # World vectors into the torso frame: R^T v.
            imu = self._imu((r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz,
                             r02 * wx + r12 * wy + r22 * wz,
                             r00 * ax + r10 * ay + r20 * az, r01 * ax + r11 * ay + r21 * az,
                             r02 * ax + r12 * ay + r22 * az))
            tilt = (self.roll_true, self.pitch_true) if self._ideal else self._estimate_tilt(*imu)
        else:
            imu, tilt = _NO_IMU, ()

        com = skeleton.getCOM()
        self.com = com
        cx, cy, cz = com.tolist()
        # Each foot's transform once per tick, for its clearance and its contacts' sole coordinates.
        feet = [foot.getTransform().matrix().tolist() for foot in self._feet]
        clear = self._clearances(feet)
        if self.forces_on:
            if not self._samples:
                self.sample_forces()
            forces = self._forces_to_obs(self._sum_forces(feet), cx, cy, yaw)
        else:
            forces = _NO_FORCES
            self.force_total = math.nan
        # Entries 0 .. _Q0 - 1 in one write: roll, pitch, gyro, acc, loads, corners, CoP, CoM, clearances.
        obs[:_Q0] = (*tilt, *imu, *forces,
                     cx - self._com_start[0], cy - self._com_start[1], cz - self._height(cx), *clear)
        positions = skeleton.getPositions()
        if self._joints_on:
            measured = positions if self._encoder is None else self._encoder(positions)
            obs[_Q0:] = measured[self._dofs]
        else:
            obs[_Q0:] = math.nan
        # For the episode's blow-up check: a sum (and a dot product) is finite only if every entry is.
        velocities = skeleton.getVelocities()
        self.state_sum = float(_add_reduce(positions))
        self.speed = math.sqrt(float(velocities @ velocities))
        return obs

    def _foot_maps(self, feet):
        # Per foot (``feet``: the feet's transforms as nested lists), the affine maps from a world
        # point to its sole coordinates: u (0 at the rear edge, 1 at the front), v (0 right, 1 left)
        # and w (height above the sole plane).
        maps = []
        for matrix, sole in zip(feet, self._soles):
            (r00, r01, r02, ox), (r10, r11, r12, oy), (r20, r21, r22, oz), _ = matrix
            x, y, z = sole.cx, sole.cy, sole.z
            bx, by, bz = -(r00 * ox + r10 * oy + r20 * oz), -(r01 * ox + r11 * oy + r21 * oz), \
                -(r02 * ox + r12 * oy + r22 * oz)
            iu, iv = sole.inv_x, sole.inv_y
            maps.append((r00 * iu, r10 * iu, r20 * iu, 0.5 + (bx - x) * iu,
                         r01 * iv, r11 * iv, r21 * iv, 0.5 + (by - y) * iv,
                         r02, r12, r22, bz - z))
        return maps

    def _clearances(self, feet) -> list:
        """Each sole's clearance (``feet``: the feet's transforms as nested lists); sets sole_centers."""
        height, planar = self._height, self._planar
        clear = []
        for k, (matrix, sole) in enumerate(zip(feet, self._soles)):
            (r00, r01, r02, ox), (r10, r11, r12, oy), (r20, r21, r22, oz), _ = matrix
            x, y, z = sole.cx, sole.cy, sole.z
            centre_x = ox + r00 * x + r01 * y + r02 * z
            self.sole_centers[k] = (centre_x, oy + r10 * x + r11 * y + r12 * z, oz + r20 * x + r21 * y + r22 * z)
            # Clearance: lowest sole corner above the terrain beneath it. Where the ground is one
            # plane z = z0 + g x under the whole sole, that is min(corner z - g corner x) - z0.
            plane = planar(centre_x, sole.radius)
            if plane is not None:
                z0, g = plane
                a, b, c = r20 - g * r00, r21 - g * r01, r22 - g * r02
                clear.append(min([a * x + b * y + c * z for x, y, z in sole.corners]) + oz - g * ox - z0)
            else:
                clear.append(min([oz + r20 * x + r21 * y + r22 * z - height(ox + r00 * x + r01 * y + r02 * z)
                                  for x, y, z in sole.corners]))
        return clear

    def sample_forces(self) -> None:
        """Keep this physics step's contacts (point, normal force) for the period's mean."""
        points = self._points
        for contact in self._world.getLastCollisionResult().getContacts():
            nx, ny, nz = contact.normal.tolist()
            fx, fy, fz = contact.force.tolist()
            points.append((*contact.point.tolist(), abs(fx * nx + fy * ny + fz * nz)))
        self._samples += 1

    def _sum_forces(self, feet) -> tuple:
        """The period's contacts, assigned to the soles at the tick (a stance sole moves well under
        the 5 mm margin in one period), as per-foot moments: F = sum f, B = sum f u, C = sum f v,
        A = sum f u v of the normal forces (bilinear corner weights: front left = u v, ...).

        Returns (F, B, C, A) of the left sole, of the right sole, then the total force and its
        moments sum f x, sum f y."""
        maps = self._foot_maps(feet)
        lu0, lu1, lu2, lu3, lv0, lv1, lv2, lv3, lw0, lw1, lw2, lw3 = maps[0]
        ru0, ru1, ru2, ru3, rv0, rv1, rv2, rv3, rw0, rw1, rw2, rw3 = maps[1]
        u_lo, u_hi, v_lo, v_hi = self._u_lo, self._u_hi, self._v_lo, self._v_hi
        w_lo, w_hi = -_Z_MARGIN, _Z_MARGIN
        lf = lb = lc = la = rf = rb = rc = ra = 0.0
        total = sx = sy = 0.0
        contacts = []
        append = contacts.append
        # A sole's v and w are worked out only once its u (then its v) is inside the rectangle. The two
        # soles are written out, with their moments in locals: a loop over them costs 40 % more per tick.
        for px, py, pz, fn in self._points:
            total += fn
            sx += fn * px
            sy += fn * py
            u = lu0 * px + lu1 * py + lu2 * pz + lu3
            if u_lo <= u <= u_hi:
                v = lv0 * px + lv1 * py + lv2 * pz + lv3
                if v_lo <= v <= v_hi and w_lo <= lw0 * px + lw1 * py + lw2 * pz + lw3 <= w_hi:
                    u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                    v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
                    fu = fn * u
                    lf += fn
                    lb += fu
                    lc += fn * v
                    la += fu * v
                    append(((px, py, pz), fn, 0))
                    continue
            u = ru0 * px + ru1 * py + ru2 * pz + ru3
            if u_lo <= u <= u_hi:
                v = rv0 * px + rv1 * py + rv2 * pz + rv3
                if v_lo <= v <= v_hi and w_lo <= rw0 * px + rw1 * py + rw2 * pz + rw3 <= w_hi:
                    u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                    v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
                    fu = fn * u
                    rf += fn
                    rb += fu
                    rc += fn * v
                    ra += fu * v
                    append(((px, py, pz), fn, 1))
                    continue
            append(((px, py, pz), fn, -1))
        self.contacts = contacts
        self._points = []
        return lf, lb, lc, la, rf, rb, rc, ra, total, sx, sy

    def _forces_to_obs(self, forces, com_x, com_y, yaw) -> tuple:
        """The period's means of ``_sum_forces``' moments as the observation's loads, corner forces
        and centre of pressure (the 12 entries from load_l to cop_y)."""
        lf, lb, lc, la, rf, rb, rc, ra, total, sx, sy = forces
        n = self._samples
        self._samples = 0
        self.force_total = total / n
        s = self._inv_weight / n
        if total > 1e-9:
            dx, dy = sx / total - com_x, sy / total - com_y
            cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
            cop_x, cop_y = cos_yaw * dx + sin_yaw * dy, -sin_yaw * dx + cos_yaw * dy
        else:
            cop_x = cop_y = 0.0
        # load_l, load_r, then fl, fr, rl, rr of the left foot and of the right foot
        return (lf * s, rf * s,
                la * s, (lb - la) * s, (lc - la) * s, (lf - lb - lc + la) * s,
                ra * s, (rb - ra) * s, (rc - ra) * s, (rf - rb - rc + ra) * s,
                cop_x, cop_y)

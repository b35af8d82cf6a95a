"""The observation vector, filled in ``symgait.sensors.SENSOR_NAMES`` order at the control rate.

Units and frames are those documented in ``symgait.sensors``. Modelling choices made here:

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

import numpy as np

from symgait.robot import JOINT_NAMES
from symgait.sensors import N_SENSORS, sensor_index

from ._model import ACCELEROMETER_OFFSET

__all__ = ["Sensors", "neutral_observation", "GRAVITY"]

GRAVITY = 9.81
_XY_MARGIN = 0.005
_Z_MARGIN = 0.008

_ROLL, _GYRO, _ACC = sensor_index("roll"), sensor_index("gyro_x"), sensor_index("acc_x")
_LOAD, _FSR = sensor_index("load_l"), sensor_index("fsr_l_fl")   # load_l, load_r, then 2 x 4 corners
_COP, _COM, _CLEAR = sensor_index("cop_x"), sensor_index("com_x"), sensor_index("clear_l")
_Q0 = sensor_index("q_" + JOINT_NAMES[0])  # joint angles are the last 20 entries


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
    """Reads one observation from a world; keeps the state the accelerometer and metrics need."""

    def __init__(self, model, world, terrain, *, control_period: float):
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
        self._rate = 1.0 / control_period
        self._inv_weight = 1.0 / (model.mass * GRAVITY)
        self._v_imu = (0.0, 0.0, 0.0)
        self.com_start = np.zeros(3)
        self._com_start = (0.0, 0.0, 0.0)
        # Latest values the episode runner and the tests read besides the observation.
        self.com = np.zeros(3)
        self.yaw = 0.0
        self.tilt = 0.0
        self.torso_position = (0.0, 0.0, 0.0)
        self.sole_centers = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        self.force_total = 0.0
        self.state_sum = 0.0
        self.speed = 0.0
        self.contacts = []  # (point, normal force, foot: 0 left, 1 right, -1 another body)

    def start(self) -> None:
        """Call once the robot is placed: the start CoM and the accelerometer's reference velocity."""
        self.com_start = np.array(self._skeleton.getCOM())
        self._com_start = tuple(self.com_start.tolist())
        self._v_imu = tuple(self._torso.getLinearVelocity(ACCELEROMETER_OFFSET).tolist())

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
        wx, wy, wz = torso.getAngularVelocity().tolist()
        vx, vy, vz = torso.getLinearVelocity(ACCELEROMETER_OFFSET).tolist()
        ux, uy, uz = self._v_imu
        self._v_imu = (vx, vy, vz)
        rate = self._rate
        ax, ay, az = (vx - ux) * rate, (vy - uy) * rate, (vz - uz) * rate + GRAVITY
        # World vectors into the torso frame: R^T v.
        obs[_ROLL:_ACC + 3] = (
            math.atan2(r21, r22), math.asin(max(-1.0, min(1.0, -r20))),
            r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz,
            r00 * ax + r10 * ay + r20 * az, r01 * ax + r11 * ay + r21 * az, r02 * ax + r12 * ay + r22 * az)

        com = skeleton.getCOM()
        self.com = com
        cx, cy, cz = com.tolist()
        self._read_feet(obs, cx, cy, yaw)
        obs[_COM:_COM + 3] = (cx - self._com_start[0], cy - self._com_start[1], cz - self._height(cx))
        positions = skeleton.getPositions()
        obs[_Q0:] = positions[self._dofs]
        # For the episode's blow-up check: a sum (and a dot product) is finite only if every entry is.
        velocities = skeleton.getVelocities()
        self.state_sum = float(positions.sum())
        self.speed = math.sqrt(float(velocities @ velocities))
        return obs

    def _read_feet(self, obs, com_x, com_y, yaw) -> None:
        height, planar = self._height, self._planar
        # Per foot, the affine maps from a world point to its sole coordinates: u (0 at the rear
        # edge, 1 at the front), v (0 right, 1 left) and w (height above the sole plane).
        maps = []
        for k, (foot, sole) in enumerate(zip(self._feet, self._soles)):
            (r00, r01, r02, ox), (r10, r11, r12, oy), (r20, r21, r22, oz), _ = foot.getTransform().matrix().tolist()
            x, y, z = sole.cx, sole.cy, sole.z
            centre_x = ox + r00 * x + r01 * y + r02 * z
            self.sole_centers[k] = (centre_x, oy + r10 * x + r11 * y + r12 * z, oz + r20 * x + r21 * y + r22 * z)
            # local = R^T (p - o); u = 0.5 + (local_x - cx) / length, v likewise, w = local_z - z.
            bx, by, bz = -(r00 * ox + r10 * oy + r20 * oz), -(r01 * ox + r11 * oy + r21 * oz), \
                -(r02 * ox + r12 * oy + r22 * oz)
            iu, iv = sole.inv_x, sole.inv_y
            maps.append((r00 * iu, r10 * iu, r20 * iu, 0.5 + (bx - x) * iu,
                         r01 * iv, r11 * iv, r21 * iv, 0.5 + (by - y) * iv,
                         r02, r12, r22, bz - z))
            # Clearance: lowest sole corner above the terrain beneath it. Where the ground is one
            # plane z = z0 + g x under the whole sole, that is min(corner z - g corner x) - z0.
            plane = planar(centre_x, sole.radius)
            if plane is not None:
                z0, g = plane
                a, b, c = r20 - g * r00, r21 - g * r01, r22 - g * r02
                obs[_CLEAR + k] = (min([a * x + b * y + c * z for x, y, z in sole.corners])
                                   + oz - g * ox - z0)
            else:
                obs[_CLEAR + k] = min([oz + r20 * x + r21 * y + r22 * z - height(ox + r00 * x + r01 * y + r02 * z)
                                       for x, y, z in sole.corners])

        # Per foot: moments F = sum f, B = sum f u, C = sum f v, A = sum f u v of the normal forces
        # (bilinear corner weights: front left = u v, front right = u (1 - v), ...).
        lu0, lu1, lu2, lu3, lv0, lv1, lv2, lv3, lw0, lw1, lw2, lw3 = maps[0]
        ru0, ru1, ru2, ru3, rv0, rv1, rv2, rv3, rw0, rw1, rw2, rw3 = maps[1]
        u_lo, u_hi, v_lo, v_hi = self._u_lo, self._u_hi, self._v_lo, self._v_hi
        lf = lb = lc = la = rf = rb = rc = ra = 0.0
        total = sx = sy = 0.0
        contacts = []
        for contact in self._world.getLastCollisionResult().getContacts():
            px, py, pz = contact.point.tolist()
            nx, ny, nz = contact.normal.tolist()
            fx, fy, fz = contact.force.tolist()
            fn = abs(fx * nx + fy * ny + fz * nz)
            total += fn
            sx += fn * px
            sy += fn * py
            owner = -1
            u = lu0 * px + lu1 * py + lu2 * pz + lu3
            v = lv0 * px + lv1 * py + lv2 * pz + lv3
            w = lw0 * px + lw1 * py + lw2 * pz + lw3
            if u_lo <= u <= u_hi and v_lo <= v <= v_hi and -_Z_MARGIN <= w <= _Z_MARGIN:
                owner = 0
            else:
                u = ru0 * px + ru1 * py + ru2 * pz + ru3
                v = rv0 * px + rv1 * py + rv2 * pz + rv3
                w = rw0 * px + rw1 * py + rw2 * pz + rw3
                if u_lo <= u <= u_hi and v_lo <= v <= v_hi and -_Z_MARGIN <= w <= _Z_MARGIN:
                    owner = 1
            if owner >= 0:
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
                fu = fn * u
                if owner == 0:
                    lf += fn
                    lb += fu
                    lc += fn * v
                    la += fu * v
                else:
                    rf += fn
                    rb += fu
                    rc += fn * v
                    ra += fu * v
            contacts.append(((px, py, pz), fn, owner))
        self.contacts = contacts
        self.force_total = total
        s = self._inv_weight
        # load_l, load_r, then fl, fr, rl, rr of the left foot and of the right foot
        obs[_LOAD:_LOAD + 10] = (lf * s, rf * s,
                                 la * s, (lb - la) * s, (lc - la) * s, (lf - lb - lc + la) * s,
                                 ra * s, (rb - ra) * s, (rc - ra) * s, (rf - rb - rc + ra) * s)
        if total > 1e-9:
            dx, dy = sx / total - com_x, sy / total - com_y
            cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
            obs[_COP:_COP + 2] = (cos_yaw * dx + sin_yaw * dy, -sin_yaw * dx + cos_yaw * dy)
        else:
            obs[_COP:_COP + 2] = (0.0, 0.0)

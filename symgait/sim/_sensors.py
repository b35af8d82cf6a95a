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

_I = {name: sensor_index(name) for name in
      ("roll", "pitch", "gyro_x", "acc_x", "load_l", "load_r", "fsr_l_fl", "fsr_r_fl", "cop_x", "com_x",
       "clear_l", "clear_r")}
_Q0 = sensor_index("q_" + JOINT_NAMES[0])  # joint angles are the last 20 entries


def neutral_observation() -> np.ndarray:
    """An observation of the robot standing still on both feet (used for the posture at t = 0)."""
    obs = np.zeros(N_SENSORS)
    obs[_I["acc_x"] + 2] = GRAVITY
    obs[_I["load_l"]] = obs[_I["load_r"]] = 0.5
    obs[_I["fsr_l_fl"]:_I["fsr_l_fl"] + 4] = 0.125
    obs[_I["fsr_r_fl"]:_I["fsr_r_fl"] + 4] = 0.125
    obs[_I["com_x"] + 2] = 0.2
    return obs


class Sensors:
    """Reads one observation from a world; keeps the state the accelerometer and metrics need."""

    def __init__(self, model, world, terrain, *, control_period: float):
        self._model = model
        self._skeleton = model.skeleton
        self._world = world
        self._terrain = terrain
        self._torso = model.torso
        self._feet = (model.feet["l"], model.feet["r"])
        self._soles = (model.soles["l"], model.soles["r"])
        self._period = control_period
        self._weight = model.mass * GRAVITY
        self._gravity = np.array([0.0, 0.0, -GRAVITY])
        self._v_imu = None
        self.com_start = np.zeros(3)
        # Latest values the episode runner and the tests read besides the observation.
        self.com = np.zeros(3)
        self.yaw = 0.0
        self.tilt = 0.0
        self.torso_position = np.zeros(3)
        self.sole_centers = np.zeros((2, 3))
        self.force_total = 0.0
        self.contact_points = np.zeros((0, 3))
        self.contact_forces = np.zeros(0)
        self.contact_foot = np.zeros(0, dtype=int)  # 0 left, 1 right, -1 another body

    def start(self) -> None:
        """Call once the robot is placed: the start CoM and the accelerometer's reference velocity."""
        self.com_start = np.array(self._skeleton.getCOM())
        self._v_imu = np.array(self._torso.getLinearVelocity(ACCELEROMETER_OFFSET))

    def read(self, obs: np.ndarray) -> np.ndarray:
        """Fill ``obs`` (length N_SENSORS) from the current world state and return it."""
        skeleton, torso, terrain = self._skeleton, self._torso, self._terrain
        pose = torso.getWorldTransform().matrix()
        R = pose[:3, :3]
        self.torso_position = pose[:3, 3]
        # ZYX Euler angles (yaw, pitch, roll) of the torso.
        yaw = math.atan2(R[1, 0], R[0, 0])
        pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
        roll = math.atan2(R[2, 1], R[2, 2])
        self.yaw = yaw
        self.tilt = math.acos(max(-1.0, min(1.0, R[2, 2])))
        obs[_I["roll"]] = roll
        obs[_I["pitch"]] = pitch
        g = _I["gyro_x"]
        obs[g:g + 3] = R.T @ torso.getAngularVelocity()
        v_imu = np.array(torso.getLinearVelocity(ACCELEROMETER_OFFSET))
        accel = (v_imu - self._v_imu) / self._period
        self._v_imu = v_imu
        a = _I["acc_x"]
        obs[a:a + 3] = R.T @ (accel - self._gravity)

        com = np.array(skeleton.getCOM())
        self.com = com
        self._read_contacts(obs, com, yaw)
        c = _I["com_x"]
        obs[c] = com[0] - self.com_start[0]
        obs[c + 1] = com[1] - self.com_start[1]
        obs[c + 2] = com[2] - float(terrain.height(com[0]))
        obs[_Q0:] = skeleton.getPositions()[self._model.dof_of_joint]
        return obs

    def _read_contacts(self, obs, com, yaw) -> None:
        feet_poses = [foot.getWorldTransform().matrix() for foot in self._feet]
        # Clearance: lowest sole corner above the terrain beneath it.
        for k, (pose, sole) in enumerate(zip(feet_poses, self._soles)):
            corners = sole.corners @ pose[:3, :3].T + pose[:3, 3]
            obs[_I["clear_l"] + k] = float(np.min(corners[:, 2] - self._terrain.height(corners[:, 0])))
            self.sole_centers[k] = corners.mean(axis=0)

        contacts = self._world.getLastCollisionResult().getContacts()
        load0, fsr = _I["load_l"], (_I["fsr_l_fl"], _I["fsr_r_fl"])
        obs[load0] = obs[load0 + 1] = 0.0
        obs[fsr[0]:fsr[0] + 4] = 0.0
        obs[fsr[1]:fsr[1] + 4] = 0.0
        if not contacts:
            self.force_total = 0.0
            self.contact_points = np.zeros((0, 3))
            self.contact_forces = np.zeros(0)
            self.contact_foot = np.zeros(0, dtype=int)
            obs[_I["cop_x"]] = obs[_I["cop_x"] + 1] = 0.0
            return
        points = np.array([c.point for c in contacts])
        normals = np.array([c.normal for c in contacts])
        forces = np.array([c.force for c in contacts])
        fn = np.abs(np.einsum("ij,ij->i", forces, normals))
        foot = np.full(len(fn), -1)
        weight = self._weight
        for k, (pose, sole) in enumerate(zip(feet_poses, self._soles)):
            local = (points - pose[:3, 3]) @ pose[:3, :3]
            rel = local[:, :2] - sole.center
            inside = ((np.abs(rel[:, 0]) <= sole.half[0] + _XY_MARGIN)
                      & (np.abs(rel[:, 1]) <= sole.half[1] + _XY_MARGIN)
                      & (np.abs(local[:, 2] - sole.z) <= _Z_MARGIN) & (foot < 0))
            foot[inside] = k
            if not inside.any():
                continue
            f = fn[inside]
            u = np.clip(0.5 + rel[inside, 0] / (2 * sole.half[0]), 0.0, 1.0)  # 1 at the front edge
            v = np.clip(0.5 + rel[inside, 1] / (2 * sole.half[1]), 0.0, 1.0)  # 1 at the left edge
            obs[load0 + k] = f.sum() / weight
            i = fsr[k]
            obs[i] = (f * u * v).sum() / weight            # front left
            obs[i + 1] = (f * u * (1 - v)).sum() / weight  # front right
            obs[i + 2] = (f * (1 - u) * v).sum() / weight  # rear left
            obs[i + 3] = (f * (1 - u) * (1 - v)).sum() / weight  # rear right
        total = fn.sum()
        self.force_total = float(total)
        self.contact_points, self.contact_forces, self.contact_foot = points, fn, foot
        if total > 1e-9:
            cop = fn @ points / total
            dx, dy = cop[0] - com[0], cop[1] - com[1]
            cy, sy = math.cos(yaw), math.sin(yaw)
            obs[_I["cop_x"]] = cy * dx + sy * dy
            obs[_I["cop_x"] + 1] = -sy * dx + cy * dy
        else:
            obs[_I["cop_x"]] = obs[_I["cop_x"] + 1] = 0.0

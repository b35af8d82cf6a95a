"""Placing the robot in its initial posture with both soles flat on the ground, just touching."""

from __future__ import annotations

import dartpy as dart
import numpy as np

from ._model import ROOT_DOFS

__all__ = ["place_robot"]


def _nearest_rotation(matrix: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(matrix)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def place_robot(model, terrain, q20: np.ndarray, *, x_start: float = 0.0) -> None:
    """Set joint angles q20, then orient and place the floating base so the soles lie on the terrain.

    The base is rotated so that the mean sole orientation equals the ground's (a rotation about y by
    minus the slope under ``x_start``; heading along +x), shifted so the midpoint of the two sole
    centres is at (x_start, 0), and lowered until the lowest sole corner touches the surface. With a
    posture whose soles are parallel (any symmetric crouch) both soles are then flat and touching.
    All velocities are zero.
    """
    skeleton = model.skeleton
    positions = np.zeros(skeleton.getNumDofs())
    positions[model.dof_of_joint] = q20
    skeleton.setPositions(positions)
    skeleton.setVelocities(np.zeros(skeleton.getNumDofs()))
    skeleton.setAccelerations(np.zeros(skeleton.getNumDofs()))
    feet = [model.feet[s].getWorldTransform().matrix() for s in ("l", "r")]
    sole_rel = _nearest_rotation(feet[0][:3, :3] + feet[1][:3, :3])
    ground = _rot_y(-terrain.slope_at(x_start))
    base = dart.math.Isometry3()
    base.set_rotation(ground @ sole_rel.T)
    positions[:ROOT_DOFS] = dart.dynamics.FreeJoint.convertToPositions(base)
    skeleton.setPositions(positions)

    def corners():
        out = []
        for side in ("l", "r"):
            pose = model.feet[side].getWorldTransform().matrix()
            out.append(model.soles[side].corners @ pose[:3, :3].T + pose[:3, 3])
        return np.vstack(out)

    c = corners()
    middle = c.mean(axis=0)
    positions[3] -= middle[0] - x_start
    positions[4] -= middle[1]
    skeleton.setPositions(positions)
    c = corners()
    positions[5] -= float(np.min(c[:, 2] - terrain.height(c[:, 0])))
    skeleton.setPositions(positions)

"""The MX-28 position servo as DART SERVO actuators.

DART's SERVO actuator takes a joint velocity command and solves it as a constraint whose force is
capped at the joint's force limits (+/-2.5 N m here). A proportional velocity law on top,
``qdot_cmd = clip(kp (q_target - q), -v_max, v_max)``, gives a position servo with the MX-28's torque
and speed limits. It must run every physics step (``World.step()`` zeroes the commands), so it is
one vectorised expression over the whole skeleton: per-joint Python calls would double a step's cost.
"""

from __future__ import annotations

import numpy as np

from symgait.robot import LOWER, UPPER

__all__ = ["Servos", "clamp_targets"]


class Servos:
    """Holds the targets in skeleton DOF order and writes the velocity commands."""

    def __init__(self, model, *, kp: float, velocity_limit: float):
        n = model.n_dofs
        self._skeleton = model.skeleton
        self._dof_of_joint = model.dof_of_joint
        # kp is 0 on the free root joint (its "command" is a force; it must stay 0).
        self._kp = np.zeros(n)
        self._kp[model.dof_of_joint] = kp
        self._vmax = float(velocity_limit)
        self._targets = np.zeros(n)
        self._error = np.zeros(n)

    def set_targets(self, q20: np.ndarray) -> None:
        """Targets in JOINT_NAMES order, already finite and within the joint limits."""
        self._targets[self._dof_of_joint] = q20

    @property
    def targets(self) -> np.ndarray:
        return self._targets[self._dof_of_joint]

    def apply(self) -> None:
        """Write this physics step's velocity commands (call before every ``world.step()``)."""
        error = self._error
        np.subtract(self._targets, self._skeleton.getPositions(), out=error)
        np.multiply(error, self._kp, out=error)
        # minimum/maximum: np.clip's Python wrapper costs more than the arithmetic here.
        np.minimum(error, self._vmax, out=error)
        np.maximum(error, -self._vmax, out=error)
        self._skeleton.setCommands(error)


def clamp_targets(q20: np.ndarray) -> np.ndarray:
    return np.clip(q20, LOWER, UPPER)

"""Physics: one episode's DART world with its parts (robot, terrain, actuator and sensor models).

As in dm_control, the physics owns the simulated robot and answers named questions about it
(``com_position()``, ``torso_tilt()``, ...); the episode runner (``_episode``) drives it, and the
task (``symgait.walking``: conditions, seeds, score) never touches DART. A Physics is built fresh for
every episode from the URDF text (about 2.5 ms, under 0.1 % of a 10 s episode), so nothing carries
over from one episode to the next and an episode is bit-identical to one in a fresh process.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from symgait.blas import check_blas
from symgait.robot import N_JOINTS

from ._actuator import make_actuators
from ._model import load_robot
from ._randomize import WorldDraw, draw_world
from ._sensing import Sensors
from ._world import WorldConfig, build_world

__all__ = ["Physics"]


class Physics:
    """The world of one episode, drawn from ``seed`` (see ``symgait.sim._randomize``)."""

    def __init__(self, config: WorldConfig, seed: int = 0):
        check_blas()  # another CPU's BLAS kernels make other episodes: warn once
        self.config = config
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.model = model = load_robot(friction=config.friction, torso_com=config.torso_com)
        skeleton = model.skeleton
        self.draw: WorldDraw = draw_world(self.rng, config.randomization, n_bodies=skeleton.getNumBodyNodes(),
                                          n_joints=N_JOINTS)
        if self.draw.slope_deg is not None:  # this episode's ground: the config with the slope drawn
            self.config = config = replace(config, slope_deg=self.draw.slope_deg,
                                           randomization=replace(config.randomization, slope_range=None))
        friction = config.friction * self.draw.friction_scale
        if config.randomization is not None:
            self._apply_draw(friction)
        self.world, self.terrain = build_world(config, skeleton, friction=friction)
        self.actuators = make_actuators(config, model, strength=self.draw.strength,
                                        coulomb_scale=self.draw.joint_friction)
        encoder = None if config.sensors is None else self.actuators.measured
        self.sensors = Sensors(model, self.world, self.terrain, control_period=config.control_period,
                               params=config.sensors, encoder=encoder)

    def _apply_draw(self, friction: float) -> None:
        skeleton, draw = self.model.skeleton, self.draw
        for b in range(skeleton.getNumBodyNodes()):
            body = skeleton.getBodyNode(b)
            body.setMass(body.getMass() * float(draw.mass_scale[b]))
            body.setLocalCOM(np.asarray(body.getLocalCOM()) + draw.com_offset[b])
            for s in range(body.getNumShapeNodes()):
                aspect = body.getShapeNode(s).getDynamicsAspect()
                if aspect is not None:
                    aspect.setFrictionCoeff(friction)
        self.model.mass = float(skeleton.getMass())

    # Named accessors (world frame, SI units).
    def com_position(self) -> np.ndarray:
        return np.array(self.model.skeleton.getCOM())

    def com_velocity(self) -> np.ndarray:
        return np.array(self.model.skeleton.getCOMLinearVelocity())

    def torso_tilt(self) -> float:
        """Angle of the torso's z axis from vertical (rad)."""
        r22 = float(self.model.torso.getTransform().matrix()[2, 2])
        return float(np.arccos(np.clip(r22, -1.0, 1.0)))

    def joint_positions(self) -> np.ndarray:
        """True joint angles in JOINT_NAMES order (the encoders read ``actuators.measured`` of them)."""
        return self.model.skeleton.getPositions()[self.model.dof_of_joint]

    def time(self) -> float:
        return float(self.world.getTime())

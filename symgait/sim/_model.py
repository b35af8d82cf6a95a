"""The DARwIn-OP as a dartpy Skeleton: the committed URDF with a floating root and MX-28 servos.

DART orders the degrees of freedom by its own tree walk (root first, then depth first), not by
ROBOTIS ID. ``RobotModel`` holds that mapping once, as index arrays, so every 20-vector in
``JOINT_NAMES`` order goes in and out of the skeleton with one numpy fancy-index.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType

import dartpy as dart
import numpy as np

from symgait.paths import models_dir
from symgait.robot import JOINT_NAMES, N_JOINTS, load_params

__all__ = ["RobotModel", "load_robot", "urdf_path", "reduce_collision", "CONTACT_LINKS", "TORSO_COMS", "ROOT_DOFS", "TORSO", "FEET",
           "Sole"]

ROOT_DOFS = 6  # free joint: rotation (exp map, 3) then translation (3)
TORSO = "MP_BODY"
FEET = {"l": "MP_ANKLE2_L", "r": "MP_ANKLE2_R"}
# Accelerometer position in the torso frame (Webots Darwin-op.proto, facts file section 6).
ACCELEROMETER_OFFSET = np.array([-0.01, 0.0, -0.0684])


def urdf_path():
    return models_dir() / "darwin_op.urdf"


@lru_cache(maxsize=1)
def _urdf_text() -> str:
    # Read once per process: a fresh skeleton per episode then costs only the parse (~2 ms).
    return urdf_path().read_text(encoding="utf-8")


@dataclass(frozen=True)
class Sole:
    """A foot's sole rectangle in its link frame: the bottom face of the foot collision box."""

    center: np.ndarray      # (x, y) of the rectangle centre
    half: np.ndarray        # (half length, half width)
    z: float                # bottom face height in the link frame
    corners: np.ndarray     # 4 x 3, order fl, fr, rl, rr (front/rear = +x/-x, left/right = +y/-y)


def _sole(link_name: str) -> Sole:
    link = next(l for l in load_params()["links"] if l["name"] == link_name)
    # The sole is the foot box reaching lowest (the foot link has one box; be explicit anyway).
    box = min(link["collision"], key=lambda b: b["center"][2] - b["size"][2] / 2)
    if any(abs(a) > 1e-9 for a in box["rpy"]):
        raise ValueError(f"foot box of {link_name} is rotated; the sole model expects an axis-aligned box")
    cx, cy, cz = box["center"]
    hx, hy, hz = (s / 2 for s in box["size"])
    z = cz - hz
    corners = np.array([[cx + hx, cy + hy, z], [cx + hx, cy - hy, z],
                        [cx - hx, cy + hy, z], [cx - hx, cy - hy, z]])
    return Sole(np.array([cx, cy]), np.array([hx, hy]), z, corners)


@dataclass
class RobotModel:
    """A loaded skeleton and its index maps.

    ``dof_of_joint[i]`` is the skeleton DOF index of ``JOINT_NAMES[i]``; ``targets26[dof_of_joint] = q20``
    writes a 20-vector into skeleton order, ``positions[dof_of_joint]`` reads one back.
    """

    skeleton: dart.dynamics.Skeleton
    dof_of_joint: np.ndarray
    torso: dart.dynamics.BodyNode
    feet: dict
    soles: dict
    mass: float

    @property
    def n_dofs(self) -> int:
        return self.skeleton.getNumDofs()


def _torso_coms() -> dict[str, tuple[float, float, float]]:
    # The parameter table's torso row carries both (its note gives the sources): "cad", ROBOTIS' CAD figure,
    # which the URDF is built with; "webots", Darwin-op.proto's round figure 31 mm further back, the torso of
    # every model up to mx28-motor/3 (the robot tipped back in each single support: results/model/).
    body = next(link for link in load_params()["links"] if link["name"] == TORSO)
    return {"cad": tuple(body["com"]), "webots": tuple(body["com_webots"])}


# The torso's centre of mass by name (m, torso frame: x forward, z up; the origin on the shoulder axis).
TORSO_COMS = MappingProxyType(_torso_coms())


def load_robot(*, friction: float = 1.0, name: str = "darwin_op", torso_com: str = "cad") -> RobotModel:
    """A fresh skeleton: floating root, 20 joints, friction on every collision shape, the torso's
    centre of mass ``TORSO_COMS[torso_com]``.

    The joints' actuator type is the actuator model's to set (``symgait.sim._actuator``).
    """
    loader = dart.utils.DartLoader()
    options = loader.getOptions()
    options.mDefaultRootJointType = dart.utils.DartLoaderRootJointType.FLOATING
    loader.setOptions(options)
    skeleton = loader.parseSkeletonString(_urdf_text(), dart.common.Uri(""))
    if skeleton is None:
        raise RuntimeError(f"DART could not parse {urdf_path()}; rebuild it with 'python models/build_urdf.py'")
    skeleton.setName(name)
    if torso_com not in TORSO_COMS:
        raise ValueError(f"unknown torso centre of mass {torso_com!r}; choose one of {', '.join(TORSO_COMS)}")
    skeleton.getBodyNode(TORSO).setLocalCOM(np.array(TORSO_COMS[torso_com]))
    dof_names = [skeleton.getDof(i).getName() for i in range(skeleton.getNumDofs())]
    if len(dof_names) != ROOT_DOFS + N_JOINTS:
        raise RuntimeError(f"expected {ROOT_DOFS + N_JOINTS} DOFs, the URDF gives {len(dof_names)}")
    dof_of_joint = np.array([dof_names.index(n) for n in JOINT_NAMES], dtype=np.intp)
    for b in range(skeleton.getNumBodyNodes()):
        body = skeleton.getBodyNode(b)
        for s in range(body.getNumShapeNodes()):
            node = body.getShapeNode(s)
            # DART's URDF loader gives collision shapes a dynamics aspect; visual ones need none.
            if node.getCollisionAspect() is not None:
                aspect = node.getDynamicsAspect() or node.createDynamicsAspect()
                aspect.setFrictionCoeff(friction)
    return RobotModel(
        skeleton=skeleton, dof_of_joint=dof_of_joint, torso=skeleton.getBodyNode(TORSO),
        feet={s: skeleton.getBodyNode(n) for s, n in FEET.items()},
        soles={s: _sole(n) for s, n in FEET.items()}, mass=float(skeleton.getMass()))


# The links whose collision boxes the "fast" fidelity keeps: the soles and what else meets the ground
# before an episode's fall check ends it. In the reference episodes of the study's gaits (falls
# included) only the soles (MP_ANKLE2) and, in a few falls, the ankle blocks (MP_ANKLE1) touched it;
# random GP genomes also put a shin or a forearm down in the last steps before the check fired
# (results/archive/mx28-motor-1/fidelity/README.md). The other 18 boxes (torso, head, neck, shoulders, upper arms,
# pelvis, thighs) never met the ground while an episode ran, but DART updates their bounding boxes
# and visits their pairs (self pairs too, filtered only after the broad phase) at every step.
CONTACT_LINKS = ("MP_ANKLE2_L", "MP_ANKLE2_R", "MP_ANKLE1_L", "MP_ANKLE1_R", "MP_TIBIA_L", "MP_TIBIA_R",
                 "MP_ARM_LOW_L", "MP_ARM_LOW_R")


def reduce_collision(skeleton: dart.dynamics.Skeleton, keep=CONTACT_LINKS) -> int:
    """Remove the collision aspect of every shape not on a ``keep`` link; returns how many were removed.

    Call it before the skeleton joins a world: the world's collision group is built when it does
    (removing shapes from a skeleton already in a world and re-adding it made contacts' order, and so
    results, vary from run to run in a trial). Visual and dynamics aspects, masses and inertias stay.
    """
    removed = 0
    names = set(keep)
    for b in range(skeleton.getNumBodyNodes()):
        body = skeleton.getBodyNode(b)
        if body.getName() in names:
            continue
        for s in range(body.getNumShapeNodes()):
            node = body.getShapeNode(s)
            if node.getCollisionAspect() is not None:
                node.removeCollisionAspect()
                removed += 1
    return removed

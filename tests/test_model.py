"""The DARwIn-OP model: the URDF is complete, valid for a standard parser and for DART, up to date."""

import importlib.util
import math

import numpy as np
import pytest
from urdf_parser_py.urdf import URDF

from symgait.paths import models_dir
from symgait.robot import EFFORT, JOINT_NAMES, LOWER, UPPER, VELOCITY, load_params
from symgait.sim import load_robot, urdf_path


def _build_module():
    spec = importlib.util.spec_from_file_location("build_urdf", models_dir() / "build_urdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def robot():
    with open(urdf_path(), encoding="utf-8") as fh:
        return URDF.from_xml_string(fh.read())


def test_committed_urdf_is_the_scripts_output():
    assert urdf_path().read_text(encoding="utf-8") == _build_module().build_urdf_text(), \
        "models/darwin_op.urdf is stale: run 'python models/build_urdf.py'"


def test_total_mass_and_every_link_has_inertia(robot):
    assert len(robot.links) == 21
    for link in robot.links:
        assert link.inertial is not None, link.name
        assert link.inertial.mass > 0
        i = link.inertial.inertia
        tensor = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
        assert np.all(np.linalg.eigvalsh(tensor) > 0), f"{link.name} inertia is not positive definite"
    assert sum(l.inertial.mass for l in robot.links) == pytest.approx(2.925, abs=1e-3)


def test_joints_names_limits_effort_velocity(robot):
    joints = {j.name: j for j in robot.joints}
    assert set(joints) == set(JOINT_NAMES) and len(robot.joints) == 20
    for name, lower, upper in zip(JOINT_NAMES, LOWER, UPPER):
        joint = joints[name]
        assert joint.type == "revolute"
        assert (joint.limit.lower, joint.limit.upper) == (lower, upper)
        assert lower < upper
        assert joint.limit.effort == EFFORT == 2.5
        assert joint.limit.velocity == VELOCITY == 5.76
        assert joint.origin.rpy == [0.0, 0.0, 0.0]
        assert math.isclose(np.linalg.norm(joint.axis), 1.0, abs_tol=1e-3)


def test_geometry_is_boxes_only_and_matches_the_table(robot):
    table = {l["name"]: l for l in load_params()["links"]}
    for link in robot.links:
        assert link.collisions and link.visuals
        for c in link.collisions:
            assert type(c.geometry).__name__ == "Box"
        assert [list(c.geometry.size) for c in link.collisions] == [b["size"] for b in table[link.name]["collision"]]
    feet = [l for l in robot.links if l.name.startswith("MP_ANKLE2")]
    for foot in feet:  # the sole: 0.105 x 0.066 m, bottom 33.5 mm below the ankle axes
        box = foot.collisions[0]
        assert list(box.geometry.size[:2]) == [0.105, 0.066]
        assert box.origin.xyz[2] - box.geometry.size[2] / 2 == pytest.approx(-0.0335)


def test_dart_loads_it_with_a_floating_root():
    model = load_robot()
    skeleton = model.skeleton
    assert skeleton.getNumDofs() == 26 and skeleton.getNumBodyNodes() == 21
    assert skeleton.getMass() == pytest.approx(2.925, abs=1e-3)
    assert [skeleton.getDof(int(i)).getName() for i in model.dof_of_joint] == list(JOINT_NAMES)
    assert np.array_equal(skeleton.getPositionLowerLimits()[model.dof_of_joint], LOWER)
    assert np.array_equal(skeleton.getPositionUpperLimits()[model.dof_of_joint], UPPER)
    assert skeleton.getRootJoint().getType() == "FreeJoint"

"""The ROBOTIS walking module as a controller: its IK against DART's kinematics of the model, the
gait's symmetry and foot lift, its cited defaults, an episode, and the --param errors."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from symgait.robot import LEG_DOFS, LOWER, N_JOINTS, UPPER, anatomical_sign, joint_index, leg_joint
from symgait.sim.observation import N_SENSORS, sensor_index
from symgait.walking import RobotisController, RobotisParams
from symgait.walking._robotis import GYRO_COUNTS_PER_RAD_S, TICK
from symgait.walking._robotis_ik import LEG_LENGTH

LATERAL = {"hip_yaw", "hip_roll", "ankle_roll"}
STILL = np.zeros(N_SENSORS)


def _run(params, n_cycles, obs=STILL):
    """Targets and foot commands of the first n_cycles 8 ms cycles."""
    controller = RobotisController(params)
    targets, feet = [], []
    for k in range(n_cycles):
        targets.append(controller.step(k * 0.008, obs))
        feet.append({side: np.array(pose) for side, pose in controller.feet.items()})
    return np.array(targets), feet


def _anatomical(q, side):
    return np.array([q[joint_index(leg_joint(d, side))] / anatomical_sign(d, side) for d in LEG_DOFS])


@pytest.fixture(scope="module")
def model():
    from symgait.sim import load_robot

    return load_robot()


def _sole_from_hip(model, q, side):
    """The sole point (33.5 mm below the ankle axes) from the hip centre, torso frame, mm; and the foot's
    rotation in the torso frame, with the model's joints at q."""
    skeleton = model.skeleton
    positions = np.zeros(skeleton.getNumDofs())
    positions[model.dof_of_joint] = q
    skeleton.setPositions(positions)
    torso = skeleton.getBodyNode("MP_BODY").getWorldTransform()
    hip = skeleton.getBodyNode(f"MP_THIGH1_{side.upper()}").getWorldTransform()
    foot = skeleton.getBodyNode(f"MP_ANKLE2_{side.upper()}").getWorldTransform()
    r_torso = torso.rotation()
    sole = foot.translation() + foot.rotation() @ np.array([0.0, 0.0, -0.0335])
    return 1000.0 * r_torso.T @ (sole - hip.translation()), r_torso.T @ foot.rotation()


@pytest.mark.parametrize("moves", [dict(x_move=20.0), dict(x_move=-10.0, y_move=20.0), dict(x_move=10.0, a_move=15.0)])
def test_the_model_puts_each_sole_where_the_module_commands_it(model, moves):
    # No hip pitch or pelvis offset: they turn the leg after the IK, on purpose, away from its target.
    params = RobotisParams(hip_pitch_offset=0.0, pelvis_offset=0.0, balance_enable=False, stand_time=0.0,
                           ramp_fb_step=100.0, ramp_rl_step=100.0, ramp_rl_turn=100.0, **moves)
    targets, feet = _run(params, 160)
    worst = 0.0
    for k in range(80, 160, 7):
        for side in ("l", "r"):
            x, y, z, roll, pitch, yaw = feet[k][side]
            position, rotation = _sole_from_hip(model, targets[k], side)
            worst = max(worst, np.abs(position - [x, y, z - LEG_LENGTH]).max())
            # The foot turns by the commanded yaw (the module's roll and pitch are 0 here).
            assert math.atan2(rotation[1, 0], rotation[0, 0]) == pytest.approx(yaw, abs=0.005)
            assert abs(rotation[2, 0]) < 0.005 and abs(rotation[2, 1]) < 0.005
    assert worst < 1.0, f"sole {worst:.3f} mm from its command"


def test_the_legs_mirror_each_other_half_a_period_apart():
    params = RobotisParams(x_move=20.0, balance_enable=False, stand_time=0.0, ramp_fb_step=100.0)
    controller = RobotisController(params)
    assert controller.stride_duration == pytest.approx(0.600)
    targets, _ = _run(params, 300)
    half = 37                                 # 75 cycles a period; the clock meets PHASE2 at 300 ms
    start = 150                               # the third period: the step latched long before
    lateral = np.array([-1.0 if d in LATERAL else 1.0 for d in LEG_DOFS])
    for j in range(half):
        left = _anatomical(targets[start + j], "l")
        right = _anatomical(targets[start + j + half], "r")
        assert np.abs(left - lateral * right).max() <= 1.5 * TICK, j
    # The arms swing against each other about the initial pose, and the left arm's swing is the step's.
    r, l = joint_index("j_shoulder_r"), joint_index("j_shoulder_l")
    swing_r = targets[start:start + 75, r] - math.radians(-48.345)
    swing_l = targets[start:start + 75, l] - math.radians(41.313)
    assert np.abs(swing_r - swing_l).max() < 3 * TICK
    assert np.ptp(swing_l) == pytest.approx(math.radians(2 * 20.0 * 1.5), abs=0.01)


@pytest.mark.parametrize("height", [40.0, 25.0])
def test_the_swing_foot_rises_foot_height_above_the_stance_foot(height):
    params = RobotisParams(foot_height=height, stand_time=0.0, balance_enable=False)
    _, feet = _run(params, 150)
    lift_l = max(f["l"][2] - f["r"][2] for f in feet[75:150])
    lift_r = max(f["r"][2] - f["l"][2] for f in feet[75:150])
    assert lift_l == pytest.approx(height, abs=0.1) and lift_r == pytest.approx(height, abs=0.1)


def test_it_stands_in_the_initial_pose_before_it_walks():
    params = RobotisParams(x_move=20.0)
    targets, feet = _run(params, 120)
    standing = targets[:62]                    # Walking::Start at 0.5 s, cycle 63
    assert np.ptp(standing, axis=0).max() == 0.0
    assert np.allclose(feet[0]["l"], [-10.0, 2.5, 20.0, 0, 0, 0]) and np.allclose(feet[0]["r"][1], -2.5)
    assert np.ptp(targets[63:], axis=0).max() > 0.1


EXPECTED = {"x_offset": -10, "y_offset": 5, "z_offset": 20, "roll_offset": 0, "pitch_offset": 0,
            "yaw_offset": 0, "hip_pitch_offset": 13.0, "period_time": 600, "dsp_ratio": 0.1,
            "step_forward_back_ratio": 0.28, "foot_height": 40, "swing_right_left": 20.0,
            "swing_top_down": 5, "pelvis_offset": 3.0, "arm_swing_gain": 1.5, "balance_knee_gain": 0.3,
            "balance_ankle_pitch_gain": 0.9, "balance_hip_roll_gain": 0.5, "balance_ankle_roll_gain": 1.0,
            "balance_enable": True, "x_move": 0, "y_move": 0, "a_move": 0, "a_move_aim_on": False,
            "time_unit": 8}


def test_the_defaults_are_the_framework_values_they_cite():
    from dataclasses import fields

    params = RobotisParams()
    for name, value in EXPECTED.items():
        assert getattr(params, name) == value, name
    for f in fields(RobotisParams):
        source = f.metadata["source"]
        cited = re.search(r"= (-?[0-9.]+|true|false)", source)
        if f.name in EXPECTED:
            assert cited, f.name
            text = cited.group(1)
            value = {"true": True, "false": False}.get(text, None if text in ("true", "false") else float(text))
            assert value == getattr(params, f.name), f.name


def test_the_gyro_balance_opposes_a_fall():
    # Pitching forward (about +y) reads negative on the CM-730: the ankles push the toes down (plantar
    # flexion, anatomical > 0); rolling right (about +x) turns the ankles' roll to tip the body left.
    params = RobotisParams(stand_time=10.0)
    still = RobotisController(params).step(0.0, STILL)
    obs = STILL.copy()
    obs[sensor_index("gyro_y")] = 1.0
    pitched = RobotisController(params).step(0.0, obs)
    for side in ("l", "r"):
        delta = _anatomical(pitched, side) - _anatomical(still, side)
        ticks = int(round(GYRO_COUNTS_PER_RAD_S) * 0.9 * 4) * TICK   # 18 counts, gain 0.9, times 4
        assert delta[LEG_DOFS.index("ankle_pitch")] == pytest.approx(ticks, abs=1.5 * TICK)
        assert delta[LEG_DOFS.index("knee")] > 0
    obs = STILL.copy()
    obs[sensor_index("gyro_x")] = 1.0
    rolled = RobotisController(params).step(0.0, obs)
    for side in ("l", "r"):
        delta = _anatomical(rolled, side) - _anatomical(still, side)
        assert delta[LEG_DOFS.index("ankle_roll")] > 0 and delta[LEG_DOFS.index("hip_roll")] < 0
    assert RobotisController(params).sensor_inputs == ("gyro_x", "gyro_y")
    off = RobotisController(RobotisParams(stand_time=10.0, balance_enable=False))
    assert off.sensor_inputs == () and np.array_equal(off.step(0.0, obs), still)


def test_an_episode_runs_with_valid_targets():
    from symgait.sim import WorldConfig, run_episode

    controller = RobotisController(RobotisParams(x_move=10.0))
    result = run_episode(controller, WorldConfig(), duration=2.0, seed=0)
    # One tick of 250 may jump: at the first step (0.8 s) the roll rate steps by 0.8 rad/s and the gyro
    # balance answers with 0.101 rad of ankle roll (its gain times 4 ticks a count), over the 0.1 rad mark.
    assert result.invalid is None and result.jump_fraction <= 0.004
    controller.reset()
    for k in range(250):
        q = controller.step(k * 0.008, STILL)
        assert q.shape == (N_JOINTS,) and np.isfinite(q).all()
        assert (q >= LOWER).all() and (q <= UPPER).all()


def _symgait(*args):
    return subprocess.run([sys.executable, "-m", "symgait.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("args, message", [
    (["simulate", "--controller", "robotis", "--param", "x_moov=20"], "unknown robotis parameter(s) x_moov; parameters are x_offset"),
    (["simulate", "--controller", "robotis", "--param", "x_move=fast"], "--param takes NAME=VALUE"),
    (["simulate", "--controller", "robotis", "--param", "balance_enable=2"], "balance_enable must be 0 or 1"),
    (["simulate", "--controller", "robotis", "--param", "period_time=0"], "period_time must be > 0"),
    (["simulate", "--controller", "baseline", "--param", "x_move=20"], "--param sets parameters of the 'robotis'"),
    (["ablate", "baseline", "--param", "x_move=20"], "--param applies to 'robotis' only"),
    (["export", "--lang", "c", "robotis"], "not exported"),
])
def test_param_errors_are_one_line_with_exit_code_2(args, message):
    proc = _symgait(*args, "--duration", "1") if args[0] != "export" else _symgait(*args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr

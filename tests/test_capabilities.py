"""The simulated robot's capabilities (symgait.capabilities, `symgait bench model`) in real DART episodes.

Each check of the bench is a test here, shortened (fewer, shorter episodes) where it runs gaits. The
checks the current model fails are strict xfails that name the measured figure: they fail the suite the
day the model passes them, so the results and this file are updated together.
"""

import math

import pytest

from symgait.capabilities import (OneLegStance, envelope, factory_gait, no_scooting, one_leg_stance, servo_alone,
                                  step_geometry_speed)
from symgait.sim import MX28Params, WorldConfig


def test_the_robot_stands_on_one_leg_with_the_other_sole_20_mm_up():
    check, result = one_leg_stance()
    assert check.passed, check
    assert not result.fell and check.value >= 20.0
    assert check.detail["load_stance"] > 0.95          # the raised foot carries nothing


def test_on_the_previous_model_it_falls_before_the_lift():
    """mx28-motor/1's implicit damping took the stance servos' torque: the check can fail."""
    check, result = one_leg_stance(WorldConfig.mx28_v1(randomization=None))
    assert not check.passed and result.fell and result.fall_time < OneLegStance().lift_time[1]


def test_the_scripted_stance_is_level_and_over_the_left_foot():
    from symgait.robot import anatomical_sign, joint_index, leg_joint

    q = OneLegStance().step(10.0, None)
    for side in "lr":  # hip and ankle roll cancel: the feet stay flat
        hip = q[joint_index(leg_joint("hip_roll", side))] * anatomical_sign("hip_roll", side)
        ankle = q[joint_index(leg_joint("ankle_roll", side))] * anatomical_sign("ankle_roll", side)
        assert hip == pytest.approx(-ankle) and hip < 0


def test_servo_alone_reaches_the_datasheet_speed_and_sags_by_its_duty_gain():
    speed, stiffness = servo_alone()
    assert speed.passed and stiffness.passed, (speed, stiffness)
    assert speed.value == pytest.approx(MX28Params().no_load_speed, rel=0.05)
    assert speed.detail["overshoot_rad"] < 0.05


def test_servo_alone_fails_a_servo_that_is_not_the_datasheet_s():
    """A gear train ten times as viscous cannot reach the no-load speed: the check sees it."""
    speed, _ = servo_alone(MX28Params(viscous_friction=0.5))
    assert not speed.passed and speed.value < 0.8 * MX28Params().no_load_speed


def test_step_geometry_is_four_steps_lengths_a_period():
    from symgait.walking import RobotisParams

    params = RobotisParams().with_values({"x_move": 10.0})
    assert step_geometry_speed(params) == pytest.approx(4 * 0.010 / 0.6)


@pytest.fixture(scope="module")
def factory_10mm():
    return factory_gait(10.0, episodes=2, duration=10.0)


def test_the_factory_gait_steps_at_its_period_within_the_envelope(factory_10mm):
    check, results = factory_10mm
    for r in results:
        if not r.fell:
            assert r.stride_duration == pytest.approx(0.6, rel=0.1)
            assert r.duty_factor < 0.85
    assert envelope(results).passed


def test_the_factory_gait_lifts_its_feet_20_mm(factory_10mm):
    check, _ = factory_10mm
    assert check.detail["up"] == 2 and check.value >= 20.0
    assert min(check.detail["clearance_per_episode_mm"]) >= 20.0


def test_without_the_gears_load_friction_the_soles_stay_lower():
    """mx28-motor/2 (no load friction): the stance hip and ankle roll sag, the soles rise 8-10 mm."""
    from symgait.sim import run_episode
    from symgait.walking import RobotisController, RobotisParams

    gait = RobotisController(RobotisParams().with_values({"x_move": 10.0}))
    old = run_episode(gait, WorldConfig.mx28_v2(randomization=None), 8.0, seed=0)
    new = run_episode(gait, WorldConfig(randomization=None), 8.0, seed=0)
    assert new.swing_clearance >= 0.020 > 0.015 > old.swing_clearance


def test_stepping_in_place_does_not_move():
    check, _ = no_scooting(episodes=1, duration=10.0)
    assert check.passed, check


def _stepping_in_place(world):
    from symgait.sim import run_episode
    from symgait.walking import RobotisController, RobotisParams

    result = run_episode(RobotisController(RobotisParams()), world, 10.0, seed=0)
    steady = result.timeseries[result.timeseries.t > 3.0]
    soles = (steady.sole_x_l + steady.sole_x_r) / 2
    return result, math.degrees(steady.pitch_true.mean()), float((steady.com_x - soles).mean())


def test_with_webots_torso_centre_of_mass_the_robot_tips_back_and_steps_forward():
    """mx28-motor/3's torso centre of mass (Webots' round figure) puts the robot's 11 mm behind its soles
    in the walking module's stance: the torso pitches short of the 13 deg hip pitch offset and the robot
    walks forward stepping in place; with the CAD figure it stands over its soles, pitched as asked."""
    from symgait.walking import RobotisParams

    offset = RobotisParams().hip_pitch_offset
    old, old_pitch, old_com = _stepping_in_place(WorldConfig.mx28_v3(randomization=None))
    new, new_pitch, new_com = _stepping_in_place(WorldConfig(randomization=None))
    assert old.velocity > 0.015 and old_pitch < offset - 3.0 and old_com < -0.008
    assert abs(new.velocity) < 0.010 and abs(new_pitch - offset) < 1.0 and abs(new_com) < 0.003


def test_envelope_flags_an_episode_beyond_the_line():
    class Episode:
        envelope_fraction = 0.001

    assert not envelope([Episode()]).passed and math.isclose(envelope([Episode()]).value, 0.001)

"""The hand-tuned CPG on flat ground: what it does on the current model, and on the old one."""

import math

import numpy as np
import pytest

from symgait.robot import LOWER, UPPER, anatomical_sign, joint_index, leg_joint
from symgait.sim import WorldConfig, run_episode
from symgait.sim.observation import N_SENSORS
from symgait.walking import BASELINE, baseline_controller, baseline_spec


@pytest.fixture(scope="module")
def flat_walks():
    from dataclasses import replace

    from symgait.walking import WALKING, run_rate

    # the walking criterion, at 3 cm/s
    return run_rate(baseline_controller(), WorldConfig(), 30.0, episodes=10, seed=0, record=True,
                    criterion=replace(WALKING, min_velocity=0.03))


def test_stays_up_in_9_of_10_randomised_30_s_episodes_at_3_cm_per_s_within_the_line(flat_walks):
    # Worlds of seed 0 (no tuning stage saw them), on mx28-motor/4.
    up = [r for r in flat_walks.results if r.invalid is None and not r.fell and r.velocity >= 0.03]
    assert len(up) >= 9, [(r.fell, r.velocity) for r in flat_walks.results]
    assert all(r.envelope_fraction == 0.0 for r in flat_walks.results)


def test_it_steps_its_soles_up_at_its_stride(flat_walks):
    # Re-tuned on mx28-motor/4 (results/cpg_tuning/README.md): in every world it stays up in, it lifts its
    # soles, steps at its 1.543 s stride and spends under 85 % of it on both feet.
    for r in flat_walks.results:
        if not r.fell:
            assert r.swing_clearance >= 0.010 and r.duty_factor <= 0.85
            assert r.stride_duration == pytest.approx(1.543, rel=0.1)


def test_walks_by_the_criterion_in_9_of_10_worlds(flat_walks):
    assert flat_walks.successes >= 9


def test_the_cpg_tuned_on_mx28_motor_3_turns_on_this_model():
    """Lean 0.353 and compass 0.194 (the mx28-motor/3 tuning), with the torso's centre of mass 31 mm further
    forward: the torso pitches about 22 deg and the gait turns over 20 deg in 30 s, so the heading check can fail."""
    r = run_episode(baseline_controller(BASELINE.replace(lean=0.35284234682827914, compass=0.1937904199353007)),
                    WorldConfig(), 30.0, seed=0)
    assert not r.fell and abs(r.heading_change) > math.radians(20)


def test_the_cpg_tuned_on_mx28_motor_1_slides_its_soles():
    """Flexion 0.322 and sway 0.160 (the mx28-motor/1 tuning): soles 3 mm up, so the check can fail."""
    r = run_episode(baseline_controller(BASELINE.replace(flexion=0.32246911893232677, balance=0.16040135805577227)),
                    WorldConfig(), 12.0, seed=0)
    assert not r.fell and (r.swing_clearance or 0.0) < 0.010


@pytest.fixture(scope="module")
def old_flat_walk():
    from symgait.walking import VELOCITY_SERVO_BASELINE

    return run_episode(baseline_controller(VELOCITY_SERVO_BASELINE), WorldConfig.legacy(), 30.0)


def test_the_old_cpg_walked_30_s_on_the_old_model(old_flat_walk):
    from symgait.walking import VELOCITY_SERVO_BASELINE

    r = old_flat_walk
    assert r.invalid is None
    assert not r.fell
    assert r.velocity >= 0.02
    assert r.lateral_drift <= 0.25 * r.distance
    # the gait's own timing is the oscillator's: one stride per stride duration
    assert r.stride_duration == pytest.approx(VELOCITY_SERVO_BASELINE.stride_duration, rel=0.05)
    assert r.stride_length > 0.02


def test_the_old_cpgs_legs_alternated(old_flat_walk):
    ts = old_flat_walk.timeseries
    steady = ts[ts["t"] > 5.0]
    lifted_l = steady["clear_l"] > 0.002
    lifted_r = steady["clear_r"] > 0.002
    assert lifted_l.any() and lifted_r.any()
    assert not (lifted_l & lifted_r).any()  # never both feet in the air: a walk, not a run


def test_posture_is_the_anatomical_crouch():
    q = baseline_controller().step(0.0, np.zeros(N_SENSORS))
    for side in "lr":
        knee = q[joint_index(leg_joint("knee", side))] * anatomical_sign("knee", side)
        assert knee == pytest.approx(2 * BASELINE.crouch)
    assert np.all(q >= LOWER) and np.all(q <= UPPER)


def test_legs_are_mirror_images_half_a_stride_apart():
    ctrl = baseline_controller()
    obs = np.zeros(N_SENSORS)
    T = BASELINE.stride_duration
    t = 5.0  # after the ramp
    now, later = ctrl.step(t, obs), ctrl.step(t + T / 2, obs)
    for dof in ("hip_pitch", "knee", "ankle_pitch"):
        left = now[joint_index(leg_joint(dof, "l"))] * anatomical_sign(dof, "l")
        right_later = later[joint_index(leg_joint(dof, "r"))] * anatomical_sign(dof, "r")
        assert left == pytest.approx(right_later, abs=1e-12)


def test_spec_names_every_primitive():
    spec = baseline_spec()
    text = " ".join(str(spec.formula(d)) for d in spec.formulas)
    assert "bell" in text and "sin" in text
    assert not spec.uses_feedback
    assert math.isclose(spec.stride_duration, BASELINE.stride_duration)


def test_the_hand_tuned_gaits_are_named_and_only_the_fb_one_reads_sensors():
    from symgait.walking import HAND_TUNED, hand_tuned_spec

    assert set(HAND_TUNED) == {"baseline", "cpg-short", "cpg-short-fb"}
    assert [hand_tuned_spec(n).uses_feedback for n in HAND_TUNED] == [False, False, True]
    with pytest.raises(ValueError, match="choose from baseline, cpg-short, cpg-short-fb"):
        hand_tuned_spec("cpg-long")


@pytest.mark.parametrize("gain, walks", [(0.0, False), (1.0, True)])
def test_pitch_feedback_walked_a_downhill_slope_the_open_loop_gait_fell_on_under_the_old_model(gain, walks):
    # The measured claim behind the feedback reference (symgait.walking.PITCH_FEEDBACK_GAIN), on the
    # velocity-servo model it was made on: on -16 degrees the short-step CPG fell within seconds, and
    # hip-pitch feedback on torso pitch kept it walking.
    from dataclasses import replace

    from symgait.walking import FEEDBACK_INPUTS, INPUT_SYMBOLS, VELOCITY_SERVO_SHORT_STEP, FormulaController, short_step_spec

    spec = short_step_spec(params=VELOCITY_SERVO_SHORT_STEP)
    pitch = INPUT_SYMBOLS[1 + FEEDBACK_INPUTS.index("pitch")]
    spec = replace(spec, formulas={**spec.formulas, "hip_pitch": spec.formulas["hip_pitch"] + gain * pitch})
    r = run_episode(FormulaController(spec), WorldConfig.legacy(slope_deg=-16.0), 12.0, record=False)
    assert (not r.fell) == walks
    if walks:
        assert r.velocity > 0.01

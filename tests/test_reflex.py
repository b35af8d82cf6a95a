"""What the sensory pathways add to the targets (symgait.walking.reflex_terms, ``simulate --plot``),
on a real recorded DART episode of the hand-tuned pitch-feedback CPG (hip pitch += gain * pitch)."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from symgait.robot import LOWER, UPPER, anatomical_sign, joint_index, leg_joint
from symgait.sim import WorldConfig
from symgait.walking import (PITCH_FEEDBACK_GAIN, FormulaController, hand_tuned_spec, held_means, ramp,
                             reflex_terms, run_rate)


@pytest.fixture(scope="module")
def recorded():
    spec = hand_tuned_spec("cpg-short-fb")
    rate = run_rate(FormulaController(spec), WorldConfig(), 5.0, episodes=1, seed=0, record=True)
    return spec, rate.results[0].timeseries


def test_the_reflex_of_a_pitch_pathway_is_its_gain_times_pitch_from_its_mean(recorded):
    spec, series = recorded
    reflex = reflex_terms(spec, series)
    held = held_means(spec, series)
    assert set(held) == {"pitch"}
    assert held["pitch"] == pytest.approx(series.loc[series["t"] > 3.0, "pitch"].mean())
    hips = {leg_joint("hip_pitch", side) for side in ("l", "r")}
    assert {c.removeprefix("reflex_") for c in reflex.columns if c != "t"} == hips
    t = series["t"].to_numpy()
    s = np.array([ramp(x, spec.stand_time, spec.ramp_time) for x in t])
    for joint in hips:
        idx = joint_index(joint)
        target = series[f"target_{joint}"].to_numpy()
        free = (target > LOWER[idx] + 1e-6) & (target < UPPER[idx] - 1e-6)  # a clamp hides the difference
        side = joint[-1]
        expected = anatomical_sign("hip_pitch", side) * s * PITCH_FEEDBACK_GAIN * (series["pitch"] - held["pitch"])
        np.testing.assert_allclose(reflex[f"reflex_{joint}"].to_numpy()[free], expected.to_numpy()[free], atol=1e-9)
    assert np.all(reflex.loc[t < spec.stand_time].drop(columns="t").to_numpy() == 0.0)  # no reflex while standing
    assert np.abs(reflex.drop(columns="t").to_numpy()).max() > 1e-4  # and some while walking


def test_held_values_given_replace_the_means(recorded):
    spec, series = recorded
    at_zero = reflex_terms(spec, series, held={"pitch": 0.0})
    joint = leg_joint("hip_pitch", "l")
    walking = series["t"].to_numpy() > spec.stand_time + spec.ramp_time
    sign = anatomical_sign("hip_pitch", "l")
    np.testing.assert_allclose(at_zero[f"reflex_{joint}"].to_numpy()[walking],
                               sign * PITCH_FEEDBACK_GAIN * series["pitch"].to_numpy()[walking], atol=1e-9)


def test_a_gait_without_sensors_has_no_reflex(recorded):
    _, series = recorded
    assert list(reflex_terms(hand_tuned_spec("cpg-short"), series).columns) == ["t"]


def test_a_series_without_the_observation_is_refused():
    with pytest.raises(ValueError, match="record the episode"):
        reflex_terms(hand_tuned_spec("cpg-short-fb"), pd.DataFrame({"t": [0.0]}))


def test_simulate_plot_writes_the_reflex_of_a_feedback_gait(tmp_path):
    done = subprocess.run([sys.executable, "-m", "symgait.cli", "simulate", "--controller", "cpg-short-fb",
                           "--duration", "4", "--plot", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "reflex.png").stat().st_size > 0 and (tmp_path / "functional.png").exists()
    reflex = pd.read_csv(tmp_path / "reflex.csv")
    assert f"reflex_{leg_joint('hip_pitch', 'r')}" in reflex.columns
    assert "reflex.png" in done.stdout


def test_the_course_marks_are_when_the_com_reaches_each_segment():
    from symgait.cli._gait_commands import _course_marks
    from symgait.sim import COURSES

    course = COURSES["updown"]
    series = pd.DataFrame({"t": np.arange(0.0, 30.0, 0.5), "com_x": np.arange(0.0, 30.0, 0.5) * 0.05})
    marks = _course_marks("updown", series)
    starts = np.cumsum([course.start_flat] + [length for length, _ in course.segments[:-1]])
    assert [x for x, _ in course.segment_starts()] == pytest.approx(list(starts))
    assert [slope for _, slope in course.segment_starts()] == [slope for _, slope in course.segments]
    assert list(marks.values()) == pytest.approx([x / 0.05 for x in starts], abs=0.5)
    assert list(marks) == [f"{slope:+g} deg from {x:g} m" for (_, slope), x in zip(course.segments, starts)]
    assert _course_marks(None, series) == {}

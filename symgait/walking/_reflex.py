"""What a gait's sensory pathways add to its joint targets, tick by tick, over a recorded episode.

An ablation says whether a gait needs its sensors; this says what they do: at every recorded tick,
the joint targets the gait commanded minus those it would have commanded from the same observation
with its inputs held at their means over the episode (after the stand and the ramp). On a slope
transition the difference is the reflex: e.g. the ankle pitch a torso-pitch pathway adds as the
robot pitches back on meeting the slope.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from symgait.robot import JOINT_NAMES
from symgait.sim.observation import SENSOR_NAMES
from symgait.walking._ablation import held_means
from symgait.walking._gait import FormulaController, GaitSpec

__all__ = ["reflex_terms"]


def reflex_terms(spec: GaitSpec, timeseries: pd.DataFrame, *, held: dict[str, float] | None = None) -> pd.DataFrame:
    """Per recorded tick, ``t`` and ``reflex_<joint>`` (rad, model angle) for each joint whose target
    the sensory inputs move: the target from the recorded observation minus the target with every
    input held (at ``held``, by default ``held_means``). A gait without feedback has no columns but ``t``."""
    missing = [c for c in ("t", *SENSOR_NAMES) if c not in timeseries.columns]
    if missing:
        raise ValueError(f"the time series lacks {', '.join(missing[:3])}: record the episode (record=True)")
    out = pd.DataFrame({"t": timeseries["t"].to_numpy()})
    if not spec.uses_feedback or timeseries.empty:
        return out
    held = held_means(spec, timeseries) if held is None else held
    with_sensors = FormulaController(spec)
    without = FormulaController(spec.with_inputs_fixed(held))
    observations = timeseries[list(SENSOR_NAMES)].to_numpy()
    times = timeseries["t"].to_numpy()
    # The controllers are stateless (the phase is a function of time): replaying the recorded
    # observations through both gives the targets each would have commanded at each tick.
    difference = np.array([with_sensors.step(t, obs) - without.step(t, obs) for t, obs in zip(times, observations)])
    for index, joint in enumerate(JOINT_NAMES):
        if np.any(difference[:, index] != 0.0):
            out[f"reflex_{joint}"] = difference[:, index]
    return out

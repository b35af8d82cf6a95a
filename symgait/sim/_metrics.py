"""Gait events and episode metrics computed from the control-rate records.

Steps are detected from sole clearance with hysteresis, not from contact force: DART's contact solver
often puts the whole double-support load on one foot, so force alone would miss steps.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["LIFT_OFF", "TOUCH_DOWN", "gait_events", "GaitEvents", "wrap_angle"]

LIFT_OFF = 0.002    # m: a sole higher than this is in swing
TOUCH_DOWN = 0.001  # m: a swinging sole lower than this has touched down


def wrap_angle(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


class GaitEvents:
    """Touchdowns per foot (times and sole-centre x) and stance fractions after the settle time."""

    def __init__(self, touchdown_t, touchdown_x, stance_fraction):
        self.touchdown_t = touchdown_t
        self.touchdown_x = touchdown_x
        self.stance_fraction = stance_fraction

    @property
    def step_count(self) -> int:
        return sum(len(t) for t in self.touchdown_t)

    @property
    def stride_duration(self) -> float | None:
        """Mean time between successive touchdowns of the same foot (s); None below one stride."""
        gaps = np.concatenate([np.diff(t) for t in self.touchdown_t])
        return float(gaps.mean()) if gaps.size else None

    @property
    def stride_length(self) -> float | None:
        """Mean forward (x) distance between successive touchdowns of the same foot (m)."""
        gaps = np.concatenate([np.diff(x) for x in self.touchdown_x])
        return float(gaps.mean()) if gaps.size else None

    @property
    def duty_factor(self) -> float | None:
        """Mean over both feet of the fraction of time in stance (1.0 standing still)."""
        if any(f is None for f in self.stance_fraction):
            return None
        return float(np.mean(self.stance_fraction))


def gait_events(t: np.ndarray, clearance: np.ndarray, sole_x: np.ndarray, *, settle_time: float) -> GaitEvents:
    """t: (n,), clearance and sole_x: (n, 2) for the left and right sole."""
    mask = t >= settle_time
    times, xs, stance_fraction = [], [], []
    for k in range(2):
        c, x, tt = clearance[mask, k], sole_x[mask, k], t[mask]
        touch_t, touch_x = [], []
        stance = True
        n_stance = 0
        for i in range(len(c)):
            if stance and c[i] > LIFT_OFF:
                stance = False
            elif not stance and c[i] <= TOUCH_DOWN:
                stance = True
                touch_t.append(tt[i])
                touch_x.append(x[i])
            n_stance += stance
        times.append(np.array(touch_t))
        xs.append(np.array(touch_x))
        stance_fraction.append(n_stance / len(c) if len(c) else None)
    return GaitEvents(times, xs, stance_fraction)

"""What a gait formula reads: the phase and the per-leg feedback inputs, each a view of the observation.

A formula's leaves are the oscillator phase ``PHASE`` and, with feedback, the inputs of
``FEEDBACK_INPUTS``, each read from a sensor of the observation layout (``symgait.sim.observation``).
They are written for the left leg; the right leg reads the mirror image (lateral quantities negated,
own and other foot swapped), so one formula serves both legs of a symmetric gait. The GP engine
gets these names from here through the task's configuration (``PrimitiveSet.gait``); it knows no sensor.
"""

from __future__ import annotations

__all__ = ["PHASE", "FEEDBACK_SOURCES", "FEEDBACK_INPUTS", "FEEDBACK_SCALES"]

# The oscillator phase symbol (rad, in [0, 2*pi)), the one non-sensory input of every formula.
PHASE = "phi"

# Feedback input -> (sensor read by the left leg, sensor read by the right leg, sign for the right leg).
FEEDBACK_SOURCES: dict[str, tuple[str, str, float]] = {
    "roll": ("roll", "roll", -1.0),
    "pitch": ("pitch", "pitch", 1.0),
    "droll": ("gyro_x", "gyro_x", -1.0),
    "dpitch": ("gyro_y", "gyro_y", 1.0),
    "load": ("load_l", "load_r", 1.0),
    "load_other": ("load_r", "load_l", 1.0),
    "cop_x": ("cop_x", "cop_x", 1.0),
    "cop_y": ("cop_y", "cop_y", -1.0),
}
FEEDBACK_INPUTS: tuple[str, ...] = tuple(FEEDBACK_SOURCES)

# A typical magnitude of each feedback input while walking: the 99th percentile of |input| over 30 s
# episodes of the velocity-servo model's short-step CPG (symgait.walking.VELOCITY_SERVO_SHORT_STEP, on that
# model: the runs that read scaled inputs were made on it) on -14, 0 and +10 degrees, the largest of
# the three, to one significant digit. A task with scaled inputs (WalkTask.input_scales) lets a genome
# read input / scale, so that the GP's constants in [-1, 1] span useful gains for every input alike
# (torso pitch reaches 0.29 rad on -14 degrees, the centre of pressure 0.1 m, the foot load twice the weight).
FEEDBACK_SCALES: dict[str, float] = {
    "roll": 0.06, "pitch": 0.3, "droll": 0.3, "dpitch": 0.1,
    "load": 2.0, "load_other": 2.0, "cop_x": 0.1, "cop_y": 0.09,
}

"""The observation layout shared by the simulation, the controllers and the generated code.

An observation is a flat float vector in ``SENSOR_NAMES`` order (the generated C takes it as
``const double *sensors``). Units and frames:

* ``roll``, ``pitch``: torso roll and pitch (rad), ZYX Euler angles of the torso in the world frame
  (pitch > 0 leans forward: rotation about +y; roll > 0 leans to the right: rotation about +x).
* ``gyro_x/y/z``: torso angular velocity in the torso frame (rad/s).
* ``acc_x/y/z``: accelerometer, specific force in the torso frame (m/s^2; +9.81 on z standing).
* ``load_l``, ``load_r``: normal ground force under each sole divided by the robot's weight.
* ``fsr_<side>_<corner>``: the same force split over the sole's four corners (fl, fr, rl, rr:
  front/rear, left/right), as the optional FSRs measure it, divided by the weight.
* ``cop_x``, ``cop_y``: centre of pressure minus the ground projection of the centre of mass, in the
  robot's heading frame (m); 0 when no foot touches.
* ``com_x``, ``com_y``: centre of mass in the course frame relative to the start (m); ``com_z``: its
  height above the ground beneath it (m).
* ``clear_l``, ``clear_r``: lowest point of each sole above the ground beneath it (m).
* ``q_<joint>``: measured joint angles (rad), in ``JOINT_NAMES`` order.

Per-leg feedback inputs (GP sensory leaves) are written for the left leg; the right leg reads the
mirror image (lateral quantities negated, own and other foot swapped), so one formula serves both
legs of a symmetric gait.
"""

from __future__ import annotations

from symgait.robot import JOINT_NAMES

__all__ = ["SENSOR_NAMES", "N_SENSORS", "sensor_index", "FEEDBACK_INPUTS", "FEEDBACK_SOURCES",
           "FEEDBACK_SCALES", "PHASE"]

_CORNERS = ("fl", "fr", "rl", "rr")

SENSOR_NAMES: tuple[str, ...] = (
    "roll", "pitch",
    "gyro_x", "gyro_y", "gyro_z",
    "acc_x", "acc_y", "acc_z",
    "load_l", "load_r",
    *(f"fsr_l_{c}" for c in _CORNERS),
    *(f"fsr_r_{c}" for c in _CORNERS),
    "cop_x", "cop_y",
    "com_x", "com_y", "com_z",
    "clear_l", "clear_r",
    *(f"q_{j}" for j in JOINT_NAMES),
)
N_SENSORS = len(SENSOR_NAMES)
_INDEX = {n: i for i, n in enumerate(SENSOR_NAMES)}


def sensor_index(name: str) -> int:
    try:
        return _INDEX[name]
    except KeyError:
        raise ValueError(f"unknown sensor {name!r}; sensors are {', '.join(SENSOR_NAMES)}") from None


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

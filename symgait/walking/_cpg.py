"""The hand-tuned CPG: the baseline every evolved gait is compared with.

One phase oscillator per leg (the right leg half a stride behind the left, ``symgait.walking.phases``)
drives the leg DOFs through sums of motion primitives, written as a ``GaitSpec`` so that it runs,
exports and serializes exactly like an evolved gait:

* posture: a crouch of depth a (hip pitch -a - lean, knee 2a, ankle pitch -a) that keeps the soles
  flat and lowers the hip, plus a small forward lean of the torso;
* balance (rhythmic): hip roll ``A_b sin(phi)`` and ankle roll ``-A_b sin(phi)`` shift the body over the
  stance foot once per stride (the mirror rule of _gait.py makes both legs sway the same way);
* flexion (discrete): ``f = A_f bell(phi - mu)`` on the knee, with half of it taken off hip and ankle
  pitch, lifts the swing foot while keeping the sole parallel to the ground;
* compass (rhythmic): ``c = A_c sin(phi + psi)`` on hip pitch and minus it on ankle pitch swings the leg
  forward in swing and pushes it back in stance.

The parameters, their search and their justification are in ``BASELINE`` below.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import sympy

from symgait.operators import bell
from symgait.walking._gait import INPUT_SYMBOLS, FormulaController, GaitSpec
from symgait.walking._inputs import FEEDBACK_INPUTS

__all__ = ["CPGParams", "BASELINE", "SHORT_STEP", "VELOCITY_SERVO_BASELINE", "VELOCITY_SERVO_SHORT_STEP", "PITCH_FEEDBACK_GAIN", "baseline_spec", "baseline_controller",
           "short_step_spec", "pitch_feedback_spec", "HAND_TUNED", "hand_tuned_spec", "velocity_servo_spec"]

_PHI = INPUT_SYMBOLS[0]
_PITCH = INPUT_SYMBOLS[1 + FEEDBACK_INPUTS.index("pitch")]


@dataclass(frozen=True)
class CPGParams:
    """Parameters of the hand-tuned CPG (angles in rad, times in s)."""

    stride_duration: float
    crouch: float
    lean: float
    balance: float
    flexion: float
    flexion_phase: float
    compass: float
    compass_phase: float

    def replace(self, **changes) -> "CPGParams":
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return asdict(self)


# The CPG of the velocity-servo model (runs made before the MX-28 model (15 December 2026) were seeded with it and compared
# against it): the parameters of the box-model feasibility study (a bounded evolution-strategy search
# from a hand set, scored on flat ground and +/-6 degrees), kept because they walked unchanged on that
# model with the bell width fixed at BELL_K = 4 (the study used 4.64). Why each value:
#   stride_duration 1.543 s  slow and stable: at T = 1.2 s the gait falls after tiny parameter changes;
#   crouch 0.392 rad         lowers the hip 15 mm so the knees can lift the feet without stretching the leg;
#   lean 0.043 rad           brings the CoM forward over the soles (it sits behind the foot centre);
#   balance 0.163 rad        the sway must carry the ZMP past the stance foot's inner edge before lift-off;
#   flexion 0.118 rad, flexion_phase 1.747 rad  lift just after the sway peak (a little after pi/2);
#   compass 0.112 rad, compass_phase 1.340 rad  leg swing; 0.16 falls backwards.
# Measured on that model (symgait simulate --controller baseline --model velocity-servo --duration 30):
# flat ground 1.30 m, 0.044 m/s, drift 31 mm, stride 1.544 s and 0.072 m. On the MX-28 motor model it
# falls within 4 s: its crouch sags on the compliant P-only servos and the torso leans back 0.1 rad.
VELOCITY_SERVO_BASELINE = CPGParams(
    stride_duration=1.543,
    crouch=0.392,
    lean=0.043,
    balance=0.163,
    flexion=0.118,
    flexion_phase=1.747,
    compass=0.112,
    compass_phase=1.340,
)

# The CPG of the MX-28 motor model, re-tuned from the one above
# (results/archive/mx28-motor-1/cpg_tuning/: the scripts, their seeds, every candidate's score and the
# held-out result). The old CPG falls within 4 s: its crouch sags on the compliant P-only servos and the
# torso leans back 0.1 rad. How the values were found:
#   stride_duration 1.543 s  kept, so that every gait of the study is compared at the same stride;
#   the other seven          CMA-ES (the cmaes library; tune_cpg.py stages 5 and 6) on 10 randomised 20 s
#                            worlds of run seed 12, scored by the mean and the worst three worlds, with a
#                            cost for going under 0.04 m/s; of its five best, this one walked the most of
#                            10 randomised 30 s worlds of seed 13 (10 of 10): stage 6's candidate (1, 4)
#                            in stage6.jsonl, at full precision (0.01 rad more sway with 0.02 rad less
#                            flexion fell in 10 of 10 worlds in stage 5). Its start, the interim CPG
#                            (crouch 0.48, lean 0.3, balance 0.18, flexion 0.3, flexion_phase 1.75, compass
#                            0.2, compass_phase 1.70; 7 of 10 held-out worlds), came from a coarse grid,
#                            CMA-ES on 3-4 worlds (stages 1-3) and a 16-point grid (grid.py). Each value:
#   crouch 0.478 rad         a deep crouch, as the interim's: lowers the hip so the sagging servos keep the
#                            torso over the soles;
#   lean 0.353 rad           more forward hip pitch than the interim's 0.3 (the ROBOTIS walking module
#                            offsets hip pitch by 13 degrees on the real robot for the same reason);
#   balance 0.160 rad        less sway than the interim's 0.18 (candidates of stages 5-6 with over 0.19 rad
#                            fell in 72 % of their worlds);
#   flexion 0.322 rad        more knee flexion than the interim's 0.3 (under 0.29 rad: 95 % fell);
#   flexion_phase 1.784 rad  the bell's peak just after the sway's (pi/2), as in the old CPG;
#   compass 0.194, compass_phase 1.767 rad  the interim's swing, its peak 0.07 rad earlier in the stride.
# The held-out worlds (symgait simulate's seed 0) chose nothing after the interim CPG. It shuffles: its
# soles clear 2.2 mm at most there. Measured (symgait simulate --controller baseline --episodes 10
# --duration 30): results/archive/mx28-motor-1/cpg_tuning/README.md.
BASELINE = CPGParams(
    stride_duration=1.543,
    crouch=0.4781138475283504,
    lean=0.1,
    balance=0.2,
    flexion=0.7,
    flexion_phase=1.7843887661975992,
    compass=0.15,
    compass_phase=1.766744592915941,
)
# Re-tuned on mx28-motor/3 so that it steps (results/cpg_tuning/README.md): with the gears' load friction the
# crouch holds, but at flexion 0.322 and sway 0.160 (the mx28-motor/1 values below) the soles rose 3 mm and
# slid (duty factor 0.98). A grid over flexion (0.5-0.8) and sway (0.16-0.24) on 3 worlds of 20 s of the
# tuning seed 12 (grid_stepping.py, grid_8d31b9d.jsonl) chose the point that walked the most worlds by the
# criterion, then the fastest: flexion 0.7 rad (soles 19 mm up; 0.5 lifts them 6-8 mm, under the
# criterion's 10) and sway 0.2 rad (0.24 turned over 20 deg in one world of three); the other five kept.
# Re-tuned on mx28-motor/4, whose torso's centre of mass sits 31 mm further forward: the lean of 0.353 rad
# pitched the torso 22 deg and the gait turned 0.45-0.74 rad in each of 10 held-out 30 s worlds. A grid over
# lean (0.05-0.2) and compass (0.15-0.3) on 3 worlds of 30 s of seed 12 (grid_lean_compass_5af7236.jsonl):
# only compass 0.15 kept its heading in 3 of 3 (longer steps turned 0.3-1.9 rad); on 10 validation worlds of
# seed 1000 (validate_points.py, validate_5af7236.jsonl) leans 0.1, 0.15 and 0.2 walked 10 of 10, 0.05 7 of 10;
# the rule (most walked, then fastest) kept lean 0.1 rad, compass 0.15 rad.


def baseline_spec(params: CPGParams = BASELINE, *, name: str = "baseline") -> GaitSpec:
    """The hand-tuned CPG as a GaitSpec."""
    p = params
    sway = p.balance * sympy.sin(_PHI)
    flex = p.flexion * bell(_PHI - p.flexion_phase)
    swing = p.compass * sympy.sin(_PHI + p.compass_phase)
    formulas = {
        "hip_roll": sway,
        "ankle_roll": -sway,
        "hip_pitch": -flex / 2 + swing,
        "knee": flex,
        "ankle_pitch": -flex / 2 - swing,
    }
    posture = {"hip_pitch": -p.crouch - p.lean, "knee": 2 * p.crouch, "ankle_pitch": -p.crouch}
    return GaitSpec(formulas=formulas, stride_duration=p.stride_duration, posture=posture, name=name)


def baseline_controller(params: CPGParams = BASELINE) -> FormulaController:
    return FormulaController(baseline_spec(params))


# The slope references (results/archive/velocity-servo-0/slopes). On the velocity-servo model,
# cutting the leg swing from 0.112 to 0.03 rad is what let the CPG walk uphill: 0.06 walked +8 degrees,
# 0.03 walked +10 (the largest found to), at a quarter of the speed. The same cut of the re-tuned CPG is
# the short-step reference of the MX-28 model; results/archive/mx28-motor-1/rates measures what it walks
# there.
SHORT_STEP = BASELINE.replace(compass=0.03)
VELOCITY_SERVO_SHORT_STEP = VELOCITY_SERVO_BASELINE.replace(compass=0.03)
# Hip-pitch feedback on torso pitch, ``hip_pitch += k * pitch`` (a hip strategy: the torso pitching forward,
# as it does downhill, extends the hips and brings it back). Measured on the velocity-servo model's
# short-step CPG in 30 s
# episodes: on -16 degrees, k = 0.7, 0.9, 1.0, 1.2 and 1.3 walk, while 0.3, 0.5, 0.6, 0.8 and 1.1 fall after
# 7-22 s and the open-loop gait after 3.7 s; on -15, 0.15 and 0.3 walk, 0.05, 0.1, 0.2, 0.4 and 0.5 fall after
# 9-25 s (the open-loop gait after 17 s). Near its slope limit, whether a gait lasts 30 s turns on small
# changes; the feedback's robust effect is the later fall. 1.5 falls at -16 and at +10; the opposite sign
# falls at -10. Uphill it changes nothing: +11 still falls.
PITCH_FEEDBACK_GAIN = 1.0


def short_step_spec(*, name: str = "cpg-short", params: CPGParams = SHORT_STEP) -> GaitSpec:
    """The hand-tuned CPG with short steps: an open-loop reference for the slope experiments."""
    return baseline_spec(params, name=name)


def pitch_feedback_spec(gain: float = PITCH_FEEDBACK_GAIN, *, name: str = "cpg-short-fb") -> GaitSpec:
    """The short-step CPG with hand-tuned torso-pitch feedback on hip pitch: a feedback reference."""
    spec = short_step_spec(name=name)
    formulas = dict(spec.formulas)
    formulas["hip_pitch"] = formulas["hip_pitch"] + gain * _PITCH
    return replace(spec, formulas=formulas)


# The hand-tuned gaits by name: controllers of `symgait simulate`, seeds of an evolution (--seed-gait).
HAND_TUNED = {"baseline": baseline_spec, "cpg-short": short_step_spec, "cpg-short-fb": pitch_feedback_spec}


def velocity_servo_spec(name: str) -> GaitSpec:
    """A hand-tuned gait as it was on the velocity-servo model (its CPG, ``VELOCITY_SERVO_BASELINE``)."""
    if name == "baseline":
        return baseline_spec(VELOCITY_SERVO_BASELINE)
    if name == "cpg-short":
        return short_step_spec(params=VELOCITY_SERVO_SHORT_STEP)
    if name == "cpg-short-fb":
        spec = short_step_spec(name=name, params=VELOCITY_SERVO_SHORT_STEP)
        return replace(spec, formulas={**spec.formulas,
                                       "hip_pitch": spec.formulas["hip_pitch"] + PITCH_FEEDBACK_GAIN * _PITCH})
    raise ValueError(f"unknown hand-tuned gait {name!r}; choose from {', '.join(HAND_TUNED)}")


def hand_tuned_spec(name: str) -> GaitSpec:
    try:
        return HAND_TUNED[name]()
    except KeyError:
        raise ValueError(f"unknown hand-tuned gait {name!r}; choose from {', '.join(HAND_TUNED)}") from None

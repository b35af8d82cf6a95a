"""The simulation models by name, and the version each run records of the one that scored it.

Plain Python, as ``observation.py`` is: the task side (``symgait.walking``) reads the names without
loading DART. A run is scored by one model, and a fitness of one is no fitness of the other. Runs made
before the MX-28 model record none: they were scored by ``LEGACY_MODEL``.

* ``mx28-motor/4`` (current): ``/3`` with the torso's centre of mass from the ROBOTIS CAD data
  (``symgait.sim._model.TORSO_COMS``) in place of Webots' round figure, 31 mm further forward;
* ``mx28-motor/3``: ``/2`` with its gear train's load-dependent friction (BAM's model on the
  MX-64, a DART joint friction set every step from the motor's torque) on the leg joints, and the motor
  behind the gears as strong as that model needs (``symgait.sim._actuator``);
* ``mx28-motor/2``: the MX-28 as a DC motor with its speed terms in the servo law, the rotor's reflected
  inertia, at 12 V, no load friction (``MX28Params.v2()``);
* ``mx28-motor/1``: the same motor at 11.1 V with its speed terms as DART's implicit joint damping, which
  damped stance joints held by the ground as if they moved (``MX28Params.v1()``);
* ``velocity-servo/0``: velocity-constraint servos capped at a constant torque (``WorldConfig.legacy()``).
"""

from __future__ import annotations

__all__ = ["SIM_MODELS", "CURRENT_MODEL", "MX28_V3_MODEL", "MX28_V2_MODEL", "MX28_V1_MODEL", "LEGACY_MODEL", "SIM_MODEL_NAMES",
           "model_version", "MODEL_CHOICES", "WEBOTS_TORSO_MODELS"]

CURRENT_MODEL = "mx28-motor/4"
MX28_V3_MODEL = "mx28-motor/3"
MX28_V2_MODEL = "mx28-motor/2"
MX28_V1_MODEL = "mx28-motor/1"
LEGACY_MODEL = "velocity-servo/0"
SIM_MODEL_NAMES = (CURRENT_MODEL, MX28_V3_MODEL, MX28_V2_MODEL, MX28_V1_MODEL, LEGACY_MODEL)
# the CLI's --model names -> the version each simulates
MODEL_CHOICES = {"mx28": CURRENT_MODEL, "mx28-v3": MX28_V3_MODEL, "mx28-v2": MX28_V2_MODEL, "mx28-v1": MX28_V1_MODEL,
                 "velocity-servo": LEGACY_MODEL}
# actuator model (WorldConfig.actuator) -> the version of its current law
SIM_MODELS = {"mx28": CURRENT_MODEL, "velocity-servo": LEGACY_MODEL}
# the torso centre of mass of each version before the current one
WEBOTS_TORSO_MODELS = (MX28_V3_MODEL, MX28_V2_MODEL, MX28_V1_MODEL, LEGACY_MODEL)


def model_version(actuator: str, implicit_damping: bool = False, load_friction: bool = True,
                  torso_com: str = "cad") -> str:
    """The version a world of this actuator model and torso records (the MX-28 law with DART's damping is
    /1, without the gears' load friction /2, with Webots' torso centre of mass /3). A combination no
    version had (an older law with the CAD torso) is named as such: ``mx28-motor/2+cad-torso``."""
    if actuator == "mx28" and implicit_damping:
        law = MX28_V1_MODEL
    elif actuator == "mx28" and not load_friction:
        law = MX28_V2_MODEL
    elif actuator == "mx28":
        return CURRENT_MODEL if torso_com == "cad" else MX28_V3_MODEL
    else:
        law = SIM_MODELS[actuator]
    return law if torso_com == "webots" else f"{law}+{torso_com}-torso"

"""The simulation models by name, and the version each run records of the one that scored it.

Plain Python, as ``observation.py`` is: the task side (``symgait.walking``) reads the names without
loading DART. A run is scored by one model, and a fitness of one is no fitness of the other. Runs made
before the MX-28 model record none: they were scored by ``LEGACY_MODEL``.

* ``mx28-motor/3`` (current): ``/2`` with its gear train's load-dependent friction (BAM's model on the
  MX-64, a DART joint friction set every step from the motor's torque) on the leg joints, and the motor
  behind the gears as strong as that model needs (``symgait.sim._actuator``);
* ``mx28-motor/2``: the MX-28 as a DC motor with its speed terms in the servo law, the rotor's reflected
  inertia, at 12 V, no load friction (``MX28Params.v2()``);
* ``mx28-motor/1``: the same motor at 11.1 V with its speed terms as DART's implicit joint damping, which
  damped stance joints held by the ground as if they moved (``MX28Params.v1()``);
* ``velocity-servo/0``: velocity-constraint servos capped at a constant torque (``WorldConfig.legacy()``).
"""

from __future__ import annotations

__all__ = ["SIM_MODELS", "CURRENT_MODEL", "MX28_V2_MODEL", "MX28_V1_MODEL", "LEGACY_MODEL", "SIM_MODEL_NAMES",
           "model_version", "MODEL_CHOICES"]

CURRENT_MODEL = "mx28-motor/3"
MX28_V2_MODEL = "mx28-motor/2"
MX28_V1_MODEL = "mx28-motor/1"
LEGACY_MODEL = "velocity-servo/0"
SIM_MODEL_NAMES = (CURRENT_MODEL, MX28_V2_MODEL, MX28_V1_MODEL, LEGACY_MODEL)
# the CLI's --model names -> the version each simulates
MODEL_CHOICES = {"mx28": CURRENT_MODEL, "mx28-v2": MX28_V2_MODEL, "mx28-v1": MX28_V1_MODEL,
                 "velocity-servo": LEGACY_MODEL}
# actuator model (WorldConfig.actuator) -> the version of its current law
SIM_MODELS = {"mx28": CURRENT_MODEL, "velocity-servo": LEGACY_MODEL}


def model_version(actuator: str, implicit_damping: bool = False, load_friction: bool = True) -> str:
    """The version a world of this actuator model records (the MX-28 law with DART's damping is /1,
    without the gears' load friction /2)."""
    if actuator == "mx28" and implicit_damping:
        return MX28_V1_MODEL
    if actuator == "mx28" and not load_friction:
        return MX28_V2_MODEL
    return SIM_MODELS[actuator]

"""The study: the hand-tuned CPG against evolved open-loop and feedback gaits, and its claims as rates.

* ``_variants``: its kinds of evolution (what each evolves on, with what search and budget, and why)
  and the budgets of the whole study (``StudyConfig``);
* ``_experiments``: one function per experiment (``EXPERIMENTS``), each writing its tables, plots and
  command into ``results/<experiment>/``;
* ``_claims``: the headline controllers over N randomised episodes per condition, with Wilson intervals.
"""

from symgait.study._claims import RATE_CONTROLLERS, RATE_SLOPES
from symgait.study._experiments import (EXPERIMENTS, SLOPES, episode_row, run_course, run_export, run_flat,
                                        run_functional, run_rates, run_slope_evolution, run_slopes,
                                        study_controllers)
from symgait.study._variants import (ALL_KINDS, KINDS, SLOPE_TASK_KINDS, StudyConfig, Variant, kind_of,
                                     variant_settings)

__all__ = [
    "StudyConfig", "Variant", "KINDS", "ALL_KINDS", "SLOPE_TASK_KINDS", "kind_of", "variant_settings",
    "EXPERIMENTS", "run_flat", "run_slopes", "run_slope_evolution", "run_course", "run_functional", "run_export",
    "run_rates", "study_controllers", "episode_row", "SLOPES",
    "RATE_CONTROLLERS", "RATE_SLOPES",
]

"""Walking: what a gait is, where it is scored, the hand-tuned gaits, and when it walks (no DART here).

* ``_inputs``: what a formula reads, the phase and the per-leg feedback inputs (views of the
  observation layout of ``symgait.sim.observation``);
* ``_gait``: the semantics every controller shares (phases, ramp, mirror rule), ``GaitSpec`` and the
  lambdified ``FormulaController``;
* ``_task``: walking tasks and scoring (``WalkTask``: conditions, episodes and seeds, the episode
  score, the fitness) and the map between a genome and its gait;
* ``_cpg``: the hand-tuned CPGs every evolved gait is compared with;
* ``_criterion``: when an episode walks (``WalkingCriterion``, ``judge``), the one definition every
  command, bench and table uses;
* ``_rates``: claims as rates (N episodes of a controller judged by the criterion) and Wilson intervals;
* ``_termination``: ``EarlyStop``, the task's rule that ends hopeless episodes early;
* ``_ablation``: what a gait's feedback does, its inputs held at constants (``ablate``);
* ``_reflex``: what the sensory pathways add to the targets tick by tick over a recorded episode;
* ``_robotis``, ``_robotis_ik``: the ROBOTIS framework's walking module as a controller (``robotis``)
  and its leg inverse kinematics.

The simulation is imported only inside the functions that run episodes.
"""

from symgait.walking._ablation import ALL_HELD, WITH_SENSORS, Ablation, ablate, held_means, input_means
from symgait.walking._cpg import (BASELINE, HAND_TUNED, PITCH_FEEDBACK_GAIN, SHORT_STEP, VELOCITY_SERVO_BASELINE,
                                  VELOCITY_SERVO_SHORT_STEP, CPGParams, baseline_controller, baseline_spec,
                                  hand_tuned_spec, pitch_feedback_spec, short_step_spec, velocity_servo_spec)
from symgait.walking._gait import (INPUT_SYMBOLS, LATERAL_DOFS, FormulaController, GaitSpec, mirror_factor, phases,
                                   ramp, side_input_table)
from symgait.walking._inputs import FEEDBACK_INPUTS, FEEDBACK_SCALES, FEEDBACK_SOURCES, PHASE
from symgait.walking._reflex import reflex_terms
from symgait.walking._robotis import ROBOTIS, RobotisController, RobotisParams, balance_ablation
from symgait.walking._criterion import CHECKS, WALKING, Verdict, WalkingCriterion, judge
from symgait.walking._rates import (GAIT_FIGURES, WALKING_VELOCITY, WALKS_RATE, EpisodeRate, controller_stride_duration,
                                    run_rate, walked, wilson_interval)
from symgait.walking._termination import EarlyStop
from symgait.walking._task import (AGGREGATES, CURRENT_SIM_MODEL, DEFAULT_EVOLVED_DOFS, DEFAULT_POSTURE, FALL_PENALTY,
                                   FITNESS_FORMULA, INVALID_SCORE, JUMP_WEIGHT, LEGACY_SIM_MODEL,
                                   OPEN_LOOP_EARLY_FALL_PENALTY, SCORE_BAND, SIM_MODEL_NAMES, TASKS, WALK_GAP,
                                   WalkTask, check_heading_horizon, check_weight, condition_score, episode_score, gait_from_formulas,
                                   genome_from_gait, make_task, task_fitness, walks_for_fitness)

__all__ = [
    "PHASE", "FEEDBACK_SOURCES", "FEEDBACK_INPUTS", "FEEDBACK_SCALES",
    "GaitSpec", "FormulaController", "LATERAL_DOFS", "INPUT_SYMBOLS", "mirror_factor", "ramp", "phases",
    "side_input_table",
    "WalkTask", "TASKS", "make_task", "episode_score", "condition_score", "task_fitness", "check_weight", "check_heading_horizon",
    "AGGREGATES", "FITNESS_FORMULA", "INVALID_SCORE", "DEFAULT_EVOLVED_DOFS", "DEFAULT_POSTURE", "FALL_PENALTY",
    "JUMP_WEIGHT", "OPEN_LOOP_EARLY_FALL_PENALTY", "CURRENT_SIM_MODEL", "SCORE_BAND", "WALK_GAP",
    "walks_for_fitness", "LEGACY_SIM_MODEL", "SIM_MODEL_NAMES", "gait_from_formulas", "genome_from_gait",
    "CPGParams", "BASELINE", "SHORT_STEP", "VELOCITY_SERVO_BASELINE", "VELOCITY_SERVO_SHORT_STEP",
    "PITCH_FEEDBACK_GAIN", "baseline_spec", "baseline_controller", "short_step_spec", "pitch_feedback_spec",
    "HAND_TUNED", "hand_tuned_spec", "velocity_servo_spec",
    "WalkingCriterion", "Verdict", "WALKING", "judge", "CHECKS",
    "WALKING_VELOCITY", "WALKS_RATE", "walked", "wilson_interval", "EpisodeRate", "run_rate", "GAIT_FIGURES",
    "controller_stride_duration",
    "EarlyStop",
    "Ablation", "ablate", "input_means", "WITH_SENSORS", "ALL_HELD", "reflex_terms", "held_means",
    "ROBOTIS", "RobotisController", "RobotisParams", "balance_ablation",
]

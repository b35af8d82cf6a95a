"""Walking tasks: where a gait is scored and how its episodes become one fitness.

A task is plain data (``WalkTask``) plus plain functions of episodes. The fitness of a gait is the mean
(``aggregate="mean"``) or the worst (``aggregate="min"``) over the task's conditions (flat ground, slopes,
the course) of the episode score

    score = distance - drift_weight * |lateral_drift| - fall_cost - energy_weight * energy_term
            - jump_weight * jump_fraction

    distance      forward displacement of the centre of mass along the course (m)
    fall_cost     0 if the robot stayed up, else fall_penalty + early_fall_penalty * (1 - fall_time / duration)
                  (m; duration is the task's episode length, so with early_fall_penalty > 0 an early
                  fall costs more than a late one); an episode the task's ``early_stop`` rule ended
                  (no forward progress, out of the corridor; ``symgait.walking._termination``) costs
                  as a fall at the time it stopped
    energy_term   cost of transport, only when the task's energy_weight > 0
    jump_fraction share of control ticks in which some joint target moved more than 0.1 rad since the
                  tick before (``symgait.sim`` measures it): a command that chatters, faster than the
                  servo can follow, typically a gain on sensor noise. Such commands move the simulated
                  robot (by vibration), so unless they cost, the search climbs them.

and an invalid episode (NaN targets, exploding state) scores ``INVALID_SCORE``.

Walking first (``criterion``, every task made since the walking criterion; None in task dicts saved
before it, which score as above): an episode that does not walk by the task's ``WalkingCriterion``
(``judge`` at the task's stride duration, and in any case not with ``|heading_change|`` above the
criterion's heading limit: the heading itself, not only the drift across it) scores

    min(max(score, -SCORE_BAND), SCORE_BAND) - 2 SCORE_BAND - WALK_GAP - shortfall

and one that walks ``min(max(score, -SCORE_BAND), SCORE_BAND)``. A gate, not a charge weighed against
the distance: the evolved gaits of the first MX-28 model shuffled forward on flat soles with their hips at
three times the stride frequency, and any finite charge is outbid by a shuffle that goes far enough.
Clamped to the band, every walking episode scores at least ``-SCORE_BAND`` and every other at most
``-SCORE_BAND - WALK_GAP``, so a gait none of whose episodes walk can never outrank one all of whose
episodes walk, under either aggregate (a mean or a minimum of numbers on either side of the gap stays
on its side). Below the gate the usual score still ranks (a fall below a stand below a shuffle that
goes forward), less ``shortfall``: for each of the criterion's stepping, stride-time and heading checks
how far the episode is from passing it, as a fraction of its threshold capped at 1 (m), so that the
search has a slope from shuffling to stepping at the stride time. With ``episodes`` K > 1
a condition's score is the mean over K randomised worlds, the worlds of episode k of condition c drawn
from ``episode_seed(world_seed, c, k)``: every genome of a run meets the same worlds. With
``skip_after_fall``, the worlds are run in that order and those after the first fall (or early stop)
are not run: each scores as the fall did. A gait that falls in one world does not walk (the rate of
``symgait.walking._rates``), so the rest of its worlds are spent on a genome that selection ranks
among the fallers either way; the rule scores it no better than its fall. The stride
duration is fixed by the task: GP searches the formulas only. ``sim_model`` names the simulation model
that scores the task (``symgait.sim.SIM_MODELS``; runs made before the MX-28 model (15 December 2026) were scored by the
velocity-servo model). This text is saved with every run.

Until commit 0bad8dc the text said ``fall_penalty * (2 - fall_time/duration)`` but divided by the
episode's own simulated time, which ends at the fall: every fall cost exactly ``fall_penalty``. That is
what the default (early_fall_penalty 0) still computes, so runs made before then resume and reproduce.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from types import MappingProxyType
from typing import Mapping, Sequence

import sympy

from symgait.walking._criterion import WALKING, WalkingCriterion, judge, metric_value
from symgait.walking._gait import INPUT_SYMBOLS, GaitSpec
from symgait.walking._termination import EarlyStop
from symgait.quoting import quoted
from symgait.robot import LEG_DOFS
from symgait.sim.versions import CURRENT_MODEL, LEGACY_MODEL, SIM_MODEL_NAMES as _NAMES
from symgait.walking._inputs import FEEDBACK_INPUTS
from symgait.walking._terrain import check_terrain_and_pushes, with_task_worlds

__all__ = ["WalkTask", "TASKS", "make_task", "episode_score", "condition_score", "task_fitness", "check_weight",
           "check_heading_horizon",
           "AGGREGATES", "FITNESS_FORMULA", "INVALID_SCORE", "DEFAULT_EVOLVED_DOFS", "DEFAULT_POSTURE", "FALL_PENALTY",
           "JUMP_WEIGHT", "OPEN_LOOP_EARLY_FALL_PENALTY", "CURRENT_SIM_MODEL",
           "SCORE_BAND", "WALK_GAP", "walks_for_fitness", "LEGACY_SIM_MODEL", "SIM_MODEL_NAMES", "gait_from_formulas", "genome_from_gait"]

INVALID_SCORE = -5.0
# The simulation models by name (symgait.sim.versions, plain Python: the task side loads no DART).
CURRENT_SIM_MODEL = CURRENT_MODEL
LEGACY_SIM_MODEL = LEGACY_MODEL
SIM_MODEL_NAMES = _NAMES
# A fall costs more than any gait gains in an episode (1 m; 0.05 m/s walks 0.5 m in 10 s), so
# a gait that lunges forward and falls never beats one that stays up. Longer episodes need more.
FALL_PENALTY = 1.0
# Every preset charges for commands that chatter (WalkTask.jump_weight): 5 m per unit share of control
# ticks with a target jump. Without a charge, feedback runs climbed gains on sensor noise: seed 4's
# hip pitch divided by the roll rate, seed 0's was 0.6*load; their targets jumped in 76 % and 44 % of
# ticks on the 10 held-out worlds and the robots vibrated forward, out of the world in half of them.
# At 5 m a jump in 10 % of ticks costs 0.5 m, what a gait at 0.04 m/s walks in a 12 s episode, so a
# smooth walker beats a faster one that jumps that often (feedback seed 2: 0.090 m/s, 11 %).
JUMP_WEIGHT = 5.0
# In open loop the quick preset makes a fall cost this much more times the fraction of the episode it lost
# (symgait.evolution.PRESETS says why, and why not with sensory leaves).
OPEN_LOOP_EARLY_FALL_PENALTY = 2.0
# The walking gate (WalkTask.criterion): episode scores are clamped to +/- SCORE_BAND m, beyond anything an
# episode of the tasks walks (0.3 m/s for 30 s is 9 m) or loses (an invalid episode's 5 m); an episode that
# does not walk is moved 2 SCORE_BAND + WALK_GAP below the band, so it ends below every one that walks.
SCORE_BAND = 10.0
WALK_GAP = 1.0
FITNESS_FORMULA = (
    "fitness = mean (aggregate 'mean') or minimum (aggregate 'min') over conditions of the mean over their "
    "episodes of s = [distance - drift_weight*|lateral_drift| "
    "- (fell or stopped early ? fall_penalty + early_fall_penalty*(1 - end_time/episode_duration) : 0) "
    "- energy_weight*cost_of_transport - jump_weight*jump_fraction]; "
    f"invalid episode s = {INVALID_SCORE}; with a walking criterion (task.criterion not null): an episode that "
    f"walks by it (judge at the task's stride duration, and |heading_change| <= max_heading_change, times "
    f"min(1, duration/heading_horizon) with a heading_horizon) scores "
    f"clamp(s, -{SCORE_BAND:g}, {SCORE_BAND:g}), one that does not clamp(s, -{SCORE_BAND:g}, {SCORE_BAND:g}) "
    f"- {2 * SCORE_BAND + WALK_GAP:g} - shortfall, shortfall = sum over the checks swing clearance, duty factor, "
    "touchdowns, alternation, stride time and heading of min(1, how far it misses the threshold / the threshold) "
    "(so a gait that does not walk never outranks one that walks)"
)

# How the conditions' scores become one fitness. The worst condition suits a range of slopes: with the mean,
# a gait that slides far down the steepest slope outscores one that walks every slope slowly.
AGGREGATES = ("mean", "min")

DEFAULT_EVOLVED_DOFS: tuple[str, ...] = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
# Minimal prior knowledge: a crouch of 0.4 rad that keeps the soles flat, nothing about stepping.
DEFAULT_POSTURE: Mapping[str, float] = MappingProxyType({"hip_pitch": -0.4, "knee": 0.8, "ankle_pitch": -0.4})


def check_weight(name: str, value) -> float:
    """A penalty or weight of the fitness (m): a finite number >= 0, as a float; ValueError otherwise."""
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (numeric and math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a number of metres >= 0 and finite, got {quoted(value)}")
    return float(value)


def check_heading_horizon(name: str, value) -> float:
    """A heading horizon (s, ``WalkTask.heading_horizon``): a finite number > 0, as a float; ValueError otherwise."""
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (numeric and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number of seconds, got {quoted(value)}")
    return float(value)


@dataclass(frozen=True)
class WalkTask:
    """Where and how long a gait is tried, and how its episodes are scored."""

    name: str
    slopes: tuple[float, ...] = (0.0,)
    course: str | None = None
    duration: float = 10.0
    stride_duration: float = 1.543
    evolved_dofs: tuple[str, ...] = DEFAULT_EVOLVED_DOFS
    posture: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_POSTURE))
    drift_weight: float = 0.5
    energy_weight: float = 0.0
    # Metres a gait loses per unit share of ticks with a target jump (0, as every run before
    # 17 December 2026: chatter was free).
    jump_weight: float = 0.0
    amplitude: float = 0.15
    fall_penalty: float = FALL_PENALTY
    early_fall_penalty: float = 0.0
    aggregate: str = "mean"
    # Feedback input -> the scale a genome reads it in (input / scale); absent inputs read in their
    # physical units. Empty for every run made before scaled inputs (commit 1bb3021); see symgait.walking.FEEDBACK_SCALES.
    input_scales: Mapping[str, float] = field(default_factory=dict)
    # Randomised episodes per condition, the seed their worlds are drawn from (the run's seed), and the
    # simulation model (symgait.sim.SIM_MODELS) that scores them.
    episodes: int = 1
    world_seed: int = 0
    sim_model: str = CURRENT_SIM_MODEL
    # The termination rule of hopeless episodes (None: every episode runs its whole length, as every
    # run made before the rule did).
    early_stop: EarlyStop | None = EarlyStop()
    # With K > 1: a condition's worlds after one where the gait fell (was stopped, went invalid) are not run, and
    # each scores as that one (False, as every run before 17 December 2026: all K are run).
    skip_after_fall: bool = False
    # Terrain and disturbances of the randomised worlds (none in every run made before them):
    # slope_range, None or (low, high) degrees: one more condition, after the others, whose episodes each
    # draw a uniform slope in it; pushes, magnitudes (N): every episode of every condition is pushed once by
    # one of them, at an instant within the episode, for push_duration s, in a direction push_directions
    # draws ("uniform" angle or "axes": front, back, left, right); world_ranges, the model's randomisation
    # ranges changed by name (symgait.sim.MODEL_RANGES: friction, mass, ...; empty: the model's own).
    slope_range: tuple[float, float] | None = None
    pushes: tuple[float, ...] = ()
    push_directions: str = "uniform"
    push_duration: float = 0.1
    world_ranges: Mapping[str, float] = field(default_factory=dict)
    # The gate of the module docstring: only an episode that walks by this criterion at the task's stride
    # duration scores above the others (None, as every task saved before it: the plain score).
    criterion: WalkingCriterion | None = WALKING
    # With a horizon H (s) the gate's heading limit is the criterion's max_heading_change per H seconds, its
    # share for a shorter episode (8 deg in 12 s at H = 30 s, a claim's length): a gait that turns 1.5 deg/s
    # passes 20 deg over a 12 s training episode and fails it over a 30 s claim. None (the default, and every
    # task saved before it): the whole limit over any episode.
    heading_horizon: float | None = None

    def __post_init__(self):
        if isinstance(self.criterion, dict):
            try:
                object.__setattr__(self, "criterion", WalkingCriterion(**self.criterion))
            except TypeError:
                raise ValueError(f"criterion must be null or the thresholds of a WalkingCriterion, "
                                 f"got {self.criterion!r}") from None
        if self.criterion is not None and not isinstance(self.criterion, WalkingCriterion):
            raise ValueError(f"criterion must be null or a WalkingCriterion's thresholds, got {self.criterion!r}")
        if isinstance(self.early_stop, dict):
            object.__setattr__(self, "early_stop", EarlyStop.from_dict(self.early_stop))
        if self.early_stop is not None and not isinstance(self.early_stop, EarlyStop):
            raise ValueError(f"early_stop must be null or an object of after, min_velocity, corridor, "
                             f"got {self.early_stop!r}")
        if not isinstance(self.skip_after_fall, bool):
            raise ValueError(f"skip_after_fall must be true or false, got {self.skip_after_fall!r}")
        if isinstance(self.episodes, bool) or not isinstance(self.episodes, int) or not 1 <= self.episodes <= 1000:
            raise ValueError(f"episodes (randomised episodes per condition) must be an integer >= 1, got {self.episodes!r}")
        if isinstance(self.world_seed, bool) or not isinstance(self.world_seed, int) or self.world_seed < 0:
            raise ValueError(f"world_seed must be an integer >= 0, got {self.world_seed!r}")
        if self.sim_model not in SIM_MODEL_NAMES:
            raise ValueError(f"unknown simulation model {self.sim_model!r}; known: {', '.join(SIM_MODEL_NAMES)}")
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise ValueError(f"duration must be a positive number of seconds, got {self.duration}")
        if not (self.stride_duration > 0 and math.isfinite(self.stride_duration)):
            raise ValueError(f"stride duration must be a positive number of seconds, got {self.stride_duration}")
        if not self.slopes and self.course is None and self.slope_range is None:
            raise ValueError("a task needs at least one slope, a course or a slope range")
        for s in self.slopes:
            if not (math.isfinite(s) and abs(s) <= 30):
                raise ValueError(f"slopes must be within +/-30 degrees, got {s}")
        for dof in self.evolved_dofs:
            if dof not in LEG_DOFS:
                raise ValueError(f"unknown leg DOF {dof!r}; choose from {', '.join(LEG_DOFS)}")
        if not (self.amplitude > 0 and math.isfinite(self.amplitude)):
            raise ValueError(f"amplitude must be a positive number of radians, got {self.amplitude}")
        for name in ("fall_penalty", "early_fall_penalty", "jump_weight"):
            check_weight(name, getattr(self, name))
        if self.aggregate not in AGGREGATES:
            raise ValueError(f"aggregate must be one of {', '.join(AGGREGATES)}, got {self.aggregate!r}")
        for name, scale in dict(self.input_scales).items():
            if name not in FEEDBACK_INPUTS:
                raise ValueError(f"input_scales: unknown feedback input {name!r}; inputs are {', '.join(FEEDBACK_INPUTS)}")
            if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not (
                    math.isfinite(scale) and scale > 0):
                raise ValueError(f"input_scales: the scale of {name} must be a positive number, got {scale!r}")
        object.__setattr__(self, "input_scales", {n: float(v) for n, v in dict(self.input_scales).items()})
        if len(set(self.evolved_dofs)) != len(self.evolved_dofs) or not self.evolved_dofs:
            raise ValueError("evolved_dofs must name at least one DOF, each once")
        if self.heading_horizon is not None:
            object.__setattr__(self, "heading_horizon", check_heading_horizon("heading_horizon", self.heading_horizon))
        check_terrain_and_pushes(self)

    def heading_limit(self) -> float | None:
        """The walking gate's limit on |heading change| over one of the task's episodes (degrees)."""
        if self.criterion is None:
            return None
        share = 1.0 if self.heading_horizon is None else min(1.0, self.duration / self.heading_horizon)
        return self.criterion.max_heading_change * share

    @property
    def n_conditions(self) -> int:
        return len(self.slopes) + (self.course is not None) + (self.slope_range is not None)

    def world_configs(self):
        """The WorldConfig of every condition (imports the simulation only here)."""
        from symgait.sim import WorldConfig

        def make(**changes):
            return WorldConfig.for_model(self.sim_model, **changes)
        configs = [make(slope_deg=s) for s in self.slopes]
        if self.course is not None:
            configs.append(make(course=self.course))
        if self.slope_range is not None:
            configs.append(make())
        return [with_task_worlds(self, c, drawn_slope=i == len(configs) - 1 and self.slope_range is not None)
                for i, c in enumerate(configs)]

    def condition_names(self) -> list[str]:
        """The conditions in their order, as the results name them."""
        names = [f"slope {x:+g} deg" for x in self.slopes] + ([f"course {self.course}"] if self.course else [])
        if self.slope_range is not None:
            names.append("slopes drawn in [{:+g}, {:+g}] deg".format(*self.slope_range))
        return names

    def episode_seeds(self, condition: int) -> list[int]:
        """The seeds of the condition's K episodes (the nominal world's 0 under the old model)."""
        if self.sim_model == LEGACY_SIM_MODEL:
            return [0] * self.episodes
        from symgait.sim import episode_seed

        return [episode_seed(self.world_seed, condition, k) for k in range(self.episodes)]

    def to_dict(self) -> dict:
        data = asdict(self)
        data["posture"] = dict(self.posture)
        data["input_scales"] = dict(self.input_scales)
        data["world_ranges"] = dict(self.world_ranges)
        data["criterion"] = None if self.criterion is None else self.criterion.to_dict()
        data["fitness_formula"] = FITNESS_FORMULA
        # The simulation model's parameters (actuator, sensors, randomisation), as every condition's
        # world has them: a record of what scored the run (from_dict rebuilds them from sim_model).
        data["world"] = self.world_configs()[0].to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "WalkTask":
        fields = {k: v for k, v in data.items() if k not in ("fitness_formula", "world")}
        for key in ("slopes", "evolved_dofs"):
            if key in fields:
                fields[key] = tuple(fields[key])
        # A task saved before the MX-28 model records no model: it was scored by the velocity servos.
        fields.setdefault("sim_model", LEGACY_SIM_MODEL)
        # ... and one saved before the early-stop rule ran every episode to its end.
        fields.setdefault("early_stop", None)
        # ... and one saved before the walking gate scored every episode by its distance alone.
        fields.setdefault("criterion", None)
        # ... and one saved before the heading horizon judged the heading over the whole limit.
        fields.setdefault("heading_horizon", None)
        return cls(**fields)


def walks_for_fitness(result, task: WalkTask) -> bool:
    """Whether an episode passes the task's walking gate: walks by ``task.criterion`` at the task's
    stride duration, with its heading kept (the criterion's drift escape does not apply: a gait that
    turns by more than ``task.heading_limit()`` does not pass, however straight its CoM went)."""
    c = task.criterion
    if c is None or not judge(result, c, stride_duration=task.stride_duration).walks:
        return False
    heading = metric_value(result, "heading_change")
    return heading is not None and abs(math.degrees(heading)) <= task.heading_limit()


def _shortfall(result, task: WalkTask) -> float:
    """How far an episode is from the criterion's stepping, stride-time and heading checks: per check
    the miss as a fraction of its threshold, capped at 1 (a missing figure misses by 1)."""
    c, total, heading_limit = task.criterion, 0.0, task.heading_limit()

    def miss(value, fraction):
        return 1.0 if value is None else min(1.0, max(0.0, fraction(value)))

    total += miss(metric_value(result, "swing_clearance"), lambda v: 1.0 - v / c.min_swing_clearance
                  if c.min_swing_clearance > 0 else 0.0)
    total += miss(metric_value(result, "duty_factor"), lambda v: (v - c.max_duty_factor) / max(1e-9, 1.0 - c.max_duty_factor))
    total += miss(metric_value(result, "step_count"), lambda v: 1.0 - v / c.min_steps if c.min_steps > 0 else 0.0)
    total += miss(metric_value(result, "alternation"), lambda v: 1.0 - v / c.min_alternation if c.min_alternation > 0 else 0.0)
    total += miss(metric_value(result, "stride_duration"),
                  lambda v: abs(v - task.stride_duration) / task.stride_duration - c.stride_tolerance)
    total += miss(metric_value(result, "heading_change"),
                  lambda v: (abs(math.degrees(v)) - heading_limit) / max(1e-9, heading_limit))
    return total


def episode_score(result, task: WalkTask) -> float:
    """The score of one episode of the task, as in the module docstring."""
    score = _plain_score(result, task)
    if task.criterion is None:
        return score
    score = min(max(score, -SCORE_BAND), SCORE_BAND)
    if walks_for_fitness(result, task):
        return score
    return score - 2 * SCORE_BAND - WALK_GAP - _shortfall(result, task)


def _plain_score(result, task: WalkTask) -> float:
    if result.invalid:
        return INVALID_SCORE
    score = float(result.distance) - task.drift_weight * abs(float(result.lateral_drift))
    stopped = getattr(result, "stopped", None)
    if result.fell or stopped:
        # The episode stops at the fall, so the fraction lost is measured against the task's duration.
        end = (result.fall_time or 0.0) if result.fell else float(result.duration)
        lost = 1.0 - min(1.0, max(0.0, end / task.duration))
        score -= task.fall_penalty + task.early_fall_penalty * lost
    if task.energy_weight > 0:
        cot = result.cost_of_transport
        score -= task.energy_weight * (cot if cot is not None and math.isfinite(cot) else 10.0)
    if task.jump_weight > 0:
        score -= task.jump_weight * float(getattr(result, "jump_fraction", 0.0))
    return score if math.isfinite(score) else INVALID_SCORE


def condition_score(runs, task: WalkTask) -> float:
    """The mean score of a condition's K worlds; one not run (``skip_after_fall``) scores as the last
    that was, the fall."""
    total = sum(episode_score(r, task) for r in runs)
    missing = task.episodes - len(runs)
    if missing:
        total += missing * episode_score(runs[-1], task)
    return total / task.episodes


def task_fitness(scores: Sequence[float], task: WalkTask) -> float:
    """The fitness of a gait from its condition scores (each the mean of its K episodes)."""
    return min(scores) if task.aggregate == "min" else sum(scores) / len(scores)


def _input_substitution(task: WalkTask, *, inverse: bool = False) -> dict:
    by_name = {str(sym): sym for sym in INPUT_SYMBOLS}
    return {by_name[name]: by_name[name] * sympy.Float(scale if inverse else 1.0 / scale)
            for name, scale in task.input_scales.items()}


def gait_from_formulas(task: WalkTask, exprs: Sequence, *, name: str = "evolved") -> GaitSpec:
    """The GaitSpec of a genome: one expression per evolved DOF, on the task's posture and stride.

    A genome's expressions are in units of ``task.amplitude`` radians: the primitives (sin, cos,
    bell) have unit amplitude, so a random tree moves a joint by about that much, the range of a
    walking gait, rather than by a radian or more. The gait's formula is ``amplitude * expression``,
    with each feedback input of ``task.input_scales`` read as ``input / scale``: the gait's formulas
    are in physical units whatever the genome's, so reports and exports need no scales.
    """
    if len(exprs) != len(task.evolved_dofs):
        raise ValueError(f"genome has {len(exprs)} formulas, task evolves {len(task.evolved_dofs)} DOFs")
    scale = sympy.Float(task.amplitude)
    inputs = _input_substitution(task)
    formulas = {dof: scale * (sympy.sympify(expr).xreplace(inputs) if inputs else expr)
                for dof, expr in zip(task.evolved_dofs, exprs)}
    return GaitSpec(formulas=formulas, stride_duration=task.stride_duration,
                    posture=dict(task.posture), name=name)


def genome_from_gait(task: WalkTask, spec: GaitSpec) -> dict:
    """The genome of a gait's formulas for the task's evolved DOFs (the inverse of gait_from_formulas)."""
    inputs = _input_substitution(task, inverse=True)
    return {dof: (spec.formula(dof) / task.amplitude).xreplace(inputs) for dof in task.evolved_dofs}


TASKS: dict[str, WalkTask] = {
    "flat": WalkTask(name="flat"),
    "slope": WalkTask(name="slope", slopes=(-6.0, 0.0, 6.0)),
    "course": WalkTask(name="course", slopes=(), course="updown", duration=20.0),
}


def make_task(name: str, **overrides) -> WalkTask:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; choose from {', '.join(TASKS)}")
    base = TASKS[name].to_dict()
    base.update(overrides)  # None is a value here: course=None removes the task's course
    return WalkTask.from_dict(base)

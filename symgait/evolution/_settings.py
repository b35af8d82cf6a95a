"""The settings of an evolution run: presets, overrides, and their JSON form saved in every run."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from symgait.gp import GPConfig, PrimitiveSet
from symgait.gp._tuning import TuningConfig
from symgait.quoting import quoted
from symgait.runs import TRAINING_SEED
from symgait.serialize import FormatError
from symgait.walking import (DEFAULT_EVOLVED_DOFS, FEEDBACK_INPUTS, JUMP_WEIGHT, OPEN_LOOP_EARLY_FALL_PENALTY, PHASE,
                             WalkTask, check_heading_horizon, check_weight, make_task)

from ._from_run import FromRun
from ._screening import ScreenConfig, screen_task

__all__ = ["EvolveSettings", "PRESETS", "settings_from_preset", "SettingsError", "BUDGET_GENERATIONS"]

# The generation cap of a run given only a budget (--budget without --generations): the budget ends it.
BUDGET_GENERATIONS = 100_000


class SettingsError(ValueError):
    """Settings that cannot make a run; the message says the fix."""


@dataclass(frozen=True)
class EvolveSettings:
    """Everything that determines a run's result (evaluation backend settings do not: see run.json)."""

    preset: str
    task: WalkTask
    gp: GPConfig
    generations: int
    seed: int
    seed_with_baseline: bool = False
    timeout: float | None = None  # s per evaluation; None: 30 s + 10x the simulated time
    seed_gait: str = "baseline"   # the hand-tuned gait (symgait.walking.HAND_TUNED) seeded when seed_with_baseline
    budget: float | None = None   # episodes of the task's length (symgait.evolution._screening); None: no limit
    screen: ScreenConfig | None = None  # multi-fidelity screen before the full evaluation; None: off
    tuning: TuningConfig | None = None  # CMA-ES constant tuning (memetic GP); None: off
    from_run: FromRun | None = None  # initial genomes from an earlier run (a second stage); None: random trees

    def __post_init__(self):
        if isinstance(self.generations, bool) or not isinstance(self.generations, int) or self.generations < 1:
            raise SettingsError(f"--generations must be an integer >= 1, got {quoted(self.generations)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SettingsError(f"--seed must be a non-negative integer, got {quoted(self.seed)}")
        b = self.budget
        if b is not None and (isinstance(b, bool) or not isinstance(b, (int, float)) or not (math.isfinite(b) and b > 0)):
            raise SettingsError(f"--budget must be a positive number of episodes, got {quoted(b)}")
        if self.screen is not None:
            try:
                screen_task(self.task, self.screen)
            except ValueError as exc:
                raise SettingsError(f"--screen: {exc}") from None
        if self.timeout is not None and not (self.timeout > 0 and math.isfinite(self.timeout)):
            raise SettingsError(f"timeout must be a positive number of seconds, got {quoted(self.timeout)}")
        from symgait.walking import HAND_TUNED, hand_tuned_spec

        if self.seed_gait not in HAND_TUNED:
            raise SettingsError(f"--seed-gait must be one of {', '.join(HAND_TUNED)}, got {quoted(self.seed_gait)}")
        if self.seed_with_baseline and hand_tuned_spec(self.seed_gait).uses_feedback and not self.feedback:
            raise SettingsError(f"--seed-gait {self.seed_gait} uses sensory feedback: add --feedback or seed "
                                "an open-loop gait")
        if self.seed_with_baseline and self.gp.primitives.grammar != "none":
            from symgait.gp import Primitives
            from symgait.walking import genome_from_gait

            prims = Primitives(self.gp.primitives)
            for dof, expr in genome_from_gait(self.task, hand_tuned_spec(self.seed_gait)).items():
                why = prims.grammar.why_not(expr)
                if why:
                    raise SettingsError(f"--seed-gait {self.seed_gait}: its {dof} formula is not a sentence of the "
                                        f"{self.gp.primitives.grammar} grammar ({why}); seed it with --grammar none")
        if self.from_run is not None:
            try:
                self.from_run.parsed(self.gp)
            except FormatError as exc:
                raise SettingsError(f"--from-run {self.from_run.source}: {exc}") from None

    @property
    def feedback(self) -> bool:
        return self.gp.primitives.feedback

    @property
    def evaluation_timeout(self) -> float:
        if self.timeout is not None:
            return self.timeout
        episodes = self.task.n_conditions
        return 30.0 + 10.0 * self.task.duration * episodes

    def to_dict(self) -> dict:
        return {"preset": self.preset, "task": self.task.to_dict(), "gp": self.gp.to_dict(),
                "generations": self.generations, "seed": self.seed,
                "seed_with_baseline": self.seed_with_baseline, "timeout": self.timeout,
                "seed_gait": self.seed_gait, "budget": self.budget,
                "screen": None if self.screen is None else self.screen.to_dict(),
                "tuning": None if self.tuning is None else self.tuning.to_dict(),
                "from_run": None if self.from_run is None else self.from_run.to_dict()}

    @classmethod
    def from_dict(cls, data: dict) -> "EvolveSettings":
        try:
            return cls(preset=str(data["preset"]), task=WalkTask.from_dict(data["task"]),
                       gp=GPConfig.from_dict(data["gp"]), generations=data["generations"],
                       seed=data["seed"], seed_with_baseline=bool(data.get("seed_with_baseline", False)),
                       timeout=data.get("timeout"), seed_gait=str(data.get("seed_gait", "baseline")),
                       budget=data.get("budget"),
                       screen=None if data.get("screen") is None else ScreenConfig.from_dict(data["screen"]),
                       tuning=None if data.get("tuning") is None else TuningConfig.from_dict(data["tuning"]),
                       from_run=None if data.get("from_run") is None else FromRun.from_dict(data["from_run"]))
        except FormatError as exc:
            raise SettingsError(f"run settings: {exc}") from None
        except (KeyError, TypeError) as exc:
            raise SettingsError(f"run settings are incomplete or malformed ({exc})") from None


def _gp(population: int, feedback: bool, grammar: str = "stride", round_offspring: bool = False) -> GPConfig:
    # Per-DOF trees stay small enough to read: untyped depth 6, 25 nodes (a CPG line like
    # 0.1*bell(phi - 1.7) has 6). Constants in [-1, 1] rad cover every useful joint amplitude and phase.
    # In the motion grammar a primitive is a leaf of the construction but 4-6 canonical nodes
    # (sin(2*phi + c) is 6, the CPG's hip pitch 15): 35 nodes and depth 7 hold a sum of four weighted
    # primitives, and initial trees of construction depth 1-2 stay within them.
    primitives = PrimitiveSet.gait(phase=PHASE, inputs=FEEDBACK_INPUTS, feedback=feedback, grammar=grammar)
    if feedback and grammar != "none":
        # No protected division with sensory leaves: a sensory divisor crosses zero, a pole that turns
        # sensor noise into a bang-bang command. Feedback seed 4 walked every held-out world at 0.097 m/s
        # on hip_pitch = 0.15*pdiv(-0.793, droll) - 0.0534, its hip targets jumping by up to 2.2 rad in
        # 75 % of the 8 ms control steps on the gyro's noise. In open loop the grammar's divisor is a
        # constant, harmless, so the open-loop set keeps pdiv (and the runs made with it).
        primitives = replace(primitives, functions=tuple((name, 0.0 if name == "pdiv" else weight)
                                                         for name, weight in primitives.functions))
    if grammar == "none":
        limits = dict(max_depth=6, max_size=25, init_depth=(1, 3))
    else:
        limits = dict(max_depth=7, max_size=35, init_depth=(1, 2))
    return GPConfig(slots=DEFAULT_EVOLVED_DOFS, primitives=primitives, population_size=population, **limits,
                    elite=max(1, population // 16), tournament_size=3, unique_offspring=True,
                    round_offspring=round_offspring)


# --restart-after counts a generation as progress when the best fitness rises by more than 5 cm, what
# the CPG walks in 1.2 s: feedback seed 3's best stood still from generation 0 and crept from -0.260
# to -0.235 in 14 steps of millimetres, so with any rise counting it would never have restarted.
RESTART_GAIN = 0.05

# name -> (task name, task overrides, population, generations, feedback, open-loop task overrides)
# quick scores every genome on 3 randomised worlds, because a gait trained on one walks that one only, and
# judges the walking gate's heading per 30 s (8 deg in its 12 s episodes, WalkTask.heading_horizon), because
# with the whole 20 deg in 12 s a steady turn that fails a 30 s claim passes training (seed 1's chosen gait
# turned out of 4 of 10 held-out worlds). results/main_command/ measures both: with the horizon the chosen
# gaits of seeds 0 and 1 walked 10 of 10 held-out worlds at 1.62 and 0.78 times the CPG's speed, without it
# 10 and 5 of 10 at 0.80 and 0.89 times.
# In open loop it skips the worlds after a fall, and an early fall costs more (a forward lunge
# otherwise outscores standing still); both hurt feedback runs, so they apply without --feedback only.
# Every preset charges for commands that chatter (JUMP_WEIGHT, symgait.walking), because feedback
# gains climbed on sensor noise without it: at 5 m a jump in 10 % of the ticks costs what 0.04 m/s walks in 12 s.
# The measurements behind each: results/archive/mx28-motor-1/notes.md.
PRESETS: dict[str, tuple[str, dict, int, int, bool, dict]] = {
    "quick": ("flat", {"duration": 12.0, "episodes": 3, "jump_weight": JUMP_WEIGHT, "heading_horizon": 30.0}, 40, 14, False,
              {"skip_after_fall": True, "early_fall_penalty": OPEN_LOOP_EARLY_FALL_PENALTY}),
    "flat": ("flat", {"duration": 12.0, "jump_weight": JUMP_WEIGHT}, 60, 25, False, {}),
    "slope": ("slope", {"duration": 12.0, "jump_weight": JUMP_WEIGHT}, 60, 25, True, {}),
    "course": ("course", {"duration": 20.0, "jump_weight": JUMP_WEIGHT}, 60, 25, True, {}),
}


def _terrain_and_pushes(overrides: dict, slopes, duration: float, **worlds) -> None:
    """The task overrides of the options of terrain and disturbances given; the ranges and the push's
    duration are checked here to name the option (WalkTask checks the rest)."""
    from symgait.sim import Randomization, with_terrain_and_pushes

    for option, kwargs in (("--vary", {"ranges": worlds["world_ranges"]}),
                           ("--push-duration", {"pushes": worlds["pushes"],
                                                "push_duration": worlds["push_duration"] or 0.1})):
        try:
            with_terrain_and_pushes(Randomization(), duration, **kwargs)
        except ValueError as exc:
            raise SettingsError(f"{option}: {exc}") from None
    overrides.update({name: value for name, value in worlds.items() if value is not None})
    if worlds["slope_range"] is not None and slopes is None:  # the drawn slopes are the ground
        overrides["slopes"] = ()
        overrides["course"] = None


def settings_from_preset(preset: str = "quick", *, population: int | None = None,
                         generations: int | None = None, seed: int = TRAINING_SEED, feedback: bool | None = None,
                         slope: float | None = None, stride_duration: float | None = None,
                         duration: float | None = None, seed_with_baseline: bool = False,
                         timeout: float | None = None, slopes: tuple[float, ...] | None = None,
                         fall_penalty: float | None = None, early_fall_penalty: float | None = None,
                         jump_weight: float | None = None, seed_gait: str | None = None, aggregate: str | None = None,
                         scaled_inputs: bool = False, variation: dict | None = None,
                         grammar: str = "stride", round_offspring: bool = False,
                         budget: float | None = None, screen: float | None = None,
                         tune: bool | TuningConfig = False, episodes: int | None = None,
                         early_stop: bool = True, skip_after_fall: bool | None = None,
                         restart_after: int | None = None, slope_range: tuple[float, float] | None = None,
                         pushes: tuple[float, ...] | None = None, push_directions: str | None = None,
                         push_duration: float | None = None, world_ranges: dict | None = None,
                         heading_horizon: float | None = None) -> EvolveSettings:
    """A preset with the user's overrides; errors name the option to fix.

    scaled_inputs: genomes read each feedback input divided by its typical magnitude
    (``symgait.walking.FEEDBACK_SCALES``) rather than in physical units.
    variation: operator name -> weight, replacing the weights of the named operators only.
    grammar: "stride" (the phase only inside sin/cos/bell(phi + c), no product of them, one bell a formula:
        commands periodic and smooth in the phase and at the stride frequency, ``symgait.gp._grammar``; every
        run since the walking gate), "motion" (harmonics k*phi up to 3, products of primitives: the runs
        before it) or "none" (untyped trees, the engine of the runs before December 2026); round_offspring: round every constant a variation touched to 3 significant
        digits, as that engine did (``GPConfig.round_offspring``).
    budget: episodes (of the task's length) after which no generation starts; without ``generations``
        the budget alone ends the run.
    screen: seconds of a one-condition screen episode before the full evaluation (None: no screen).
    jump_weight: metres a gait loses per unit share of control ticks with a target jump
        (``WalkTask.jump_weight``); None: the preset's (``JUMP_WEIGHT``).
    tune: constant tuning by CMA-ES (True: the default ``TuningConfig``, or a ``TuningConfig``).
    episodes: randomised episodes per condition (default: the preset's, 3 for quick, 1 for the others); their worlds come from the run's seed.
    early_stop: end hopeless episodes early by the task's rule (``symgait.walking.EarlyStop``: no
        forward progress, out of the corridor), scored as a fall then; False runs every episode whole.
    skip_after_fall: with K > 1, run no more of a condition's worlds after a fall there, scoring each as
        the fall (``WalkTask.skip_after_fall``); None: the preset's (on in quick without feedback, off
        otherwise).
    restart_after: generations without a new best after which the search starts again from random
        trees (``GPConfig.restart_after``); None: never.
    slope_range, pushes, push_directions, push_duration, world_ranges: the terrain and disturbances of the
        task's worlds (``WalkTask``); a slope range without ``slopes`` replaces the preset's ground.
    heading_horizon: seconds over which the walking gate allows the criterion's heading change, its share
        for a shorter episode (``WalkTask.heading_horizon``); 0: the whole limit over any episode; None: the
        preset's (30 s in quick, none in the others).
    """
    if preset not in PRESETS:
        raise SettingsError(f"unknown preset {quoted(preset)}; choose from {', '.join(PRESETS)}")
    task_name, task_overrides, pop, gens, fb, open_loop_overrides = PRESETS[preset]
    feedback_on = fb if feedback is None else feedback
    if population is not None and (isinstance(population, bool) or population < 2):
        raise SettingsError(f"--population must be at least 2, got {population}")
    overrides = dict(task_overrides) if feedback_on else {**task_overrides, **open_loop_overrides}
    # Every genome of the run meets the worlds drawn from the run's seed (common random numbers).
    overrides["world_seed"] = int(seed) if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0 else 0
    if episodes is not None:
        if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
            raise SettingsError(f"--episodes must be an integer >= 1, got {quoted(episodes)}")
        overrides["episodes"] = episodes
    if not early_stop:
        overrides["early_stop"] = None
    if skip_after_fall is not None:
        if not isinstance(skip_after_fall, bool):
            raise SettingsError(f"skip_after_fall must be true or false, got {quoted(skip_after_fall)}")
        overrides["skip_after_fall"] = skip_after_fall
    if duration is not None:
        overrides["duration"] = duration
    if heading_horizon is not None:
        off = heading_horizon == 0 and not isinstance(heading_horizon, bool)
        try:  # the task's rule, checked here to name the option; 0 turns the horizon off
            overrides["heading_horizon"] = None if off else check_heading_horizon("--heading-horizon", heading_horizon)
        except ValueError as exc:
            raise SettingsError(f"{exc} (or 0: the whole limit over any episode)") from None
    if stride_duration is not None:
        overrides["stride_duration"] = stride_duration
    for name, value in (("fall_penalty", fall_penalty), ("early_fall_penalty", early_fall_penalty),
                        ("jump_weight", jump_weight)):
        if value is not None:
            try:  # the task's rule, checked here to name the option
                overrides[name] = check_weight(f"--{name.replace('_', '-')}", value)
            except ValueError as exc:
                raise SettingsError(str(exc)) from None
    if aggregate is not None:
        from symgait.walking import AGGREGATES

        if aggregate not in AGGREGATES:
            raise SettingsError(f"--aggregate must be one of {', '.join(AGGREGATES)}, got {quoted(aggregate)}")
        overrides["aggregate"] = aggregate
    if scaled_inputs:
        from symgait.walking import FEEDBACK_SCALES

        overrides["input_scales"] = dict(FEEDBACK_SCALES)
    if slope is not None:  # one slope is a list of one
        slopes = (slope,)
    if slopes is not None:
        for value in slopes:
            if not (math.isfinite(value) and abs(value) <= 30):
                raise SettingsError(f"--slope must be within +/-30 degrees, got {value}")
        if len(set(slopes)) != len(slopes):  # a repeated slope is a slip; --episodes gives more worlds of one
            raise SettingsError(f"--slope was given the same slope twice ({', '.join(f'{v:g}' for v in slopes)}): "
                                "use --episodes for more worlds of one slope")
        overrides["slopes"] = tuple(float(x) for x in slopes)
        overrides["course"] = None
    from symgait.walking import TASKS

    _terrain_and_pushes(overrides, slopes, overrides.get("duration", TASKS[task_name].duration),
                        slope_range=slope_range, pushes=pushes, push_directions=push_directions,
                        push_duration=push_duration, world_ranges=world_ranges)
    if seed_gait is not None:
        seed_with_baseline = True
    seed_gait = seed_gait or "baseline"
    from symgait.walking import HAND_TUNED, hand_tuned_spec

    if seed_with_baseline and seed_gait in HAND_TUNED:  # an unknown name is EvolveSettings' error
        # The seeded CPG must run as hand-tuned: its crouch and lean become the task's posture.
        seed_spec = hand_tuned_spec(seed_gait)
        overrides["posture"] = dict(seed_spec.posture)
        overrides.setdefault("stride_duration", seed_spec.stride_duration)
    try:
        task = make_task(task_name, **overrides)
        from symgait.gp._grammar import GRAMMARS

        if grammar not in GRAMMARS:
            raise SettingsError(f"--grammar must be one of {', '.join(GRAMMARS)}, got {quoted(grammar)}")
        gp = _gp(population or pop, feedback_on, grammar, round_offspring)
        if variation:
            try:  # GPConfig checks names and weights; the error names the option
                gp = replace(gp, variation=tuple({**dict(gp.variation), **variation}.items()))
            except ValueError as exc:
                raise SettingsError(f"--variation: {exc}") from None
        if restart_after is not None:
            if isinstance(restart_after, bool) or not isinstance(restart_after, int) or restart_after < 1:
                raise SettingsError("--restart-after must be a number of generations >= 1, "
                                    f"got {quoted(restart_after)}")
            gp = replace(gp, restart_after=restart_after, restart_gain=RESTART_GAIN)
        if gp.elite >= gp.population_size:
            gp = replace(gp, elite=gp.population_size - 1)
        if budget is not None and generations is None:
            generations = BUDGET_GENERATIONS
        if screen is not None and (isinstance(screen, bool) or not isinstance(screen, (int, float))
                                   or not (math.isfinite(screen) and screen > 0)):
            raise SettingsError(f"--screen must be a positive number of seconds, got {quoted(screen)}")
        tuning = (TuningConfig() if tune is True else tune) or None
        return EvolveSettings(preset=preset, task=task, gp=gp, generations=generations or gens, seed=seed,
                              seed_with_baseline=seed_with_baseline, timeout=timeout, seed_gait=seed_gait,
                              budget=None if budget is None else float(budget),
                              screen=None if screen is None else ScreenConfig(duration=float(screen)),
                              tuning=tuning)
    except SettingsError:
        raise
    except ValueError as exc:
        raise SettingsError(str(exc)) from None

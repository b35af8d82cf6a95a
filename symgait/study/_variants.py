"""The study's kinds of evolution: what each variant evolves on, with what search and budget, and why.

A study controller ``<kind>-s<seed>`` is the best of the run ``results/runs/<kind>-s<seed>``, made by
``variant_settings``. The kinds, in the order they were added to the study (each comment says what the
one before it left open): flat ground without and with feedback, slope tasks, and matched open-loop /
feedback pairs with a budget of their own on the ends of the slope sweep.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from symgait.evolution import EvaluatorOptions, settings_from_preset

if TYPE_CHECKING:
    from symgait.evolution import EvolveSettings

__all__ = ["StudyConfig", "Variant", "KINDS", "ALL_KINDS", "SLOPE_TASK_KINDS", "kind_of", "variant_settings"]


@dataclass(frozen=True)
class StudyConfig:
    """Budgets of the study's evolutions and evaluations (saved beside every table)."""

    results_dir: Path = Path("results")
    seeds: int = 3
    population: int = 24
    generations: int = 12
    episode: float = 10.0          # s per evaluation episode during evolution
    evaluation: float = 30.0       # s per episode when comparing controllers
    workers: int | None = None
    seed_baseline: bool = True     # evolutions start from a population holding the hand-tuned CPG
    slope_seeds: int = 2           # seeds of the (three times costlier) evolutions on the slope task
    rate_episodes: int = 10        # randomised episodes per controller and condition (study rates)

    @property
    def runs_dir(self) -> Path:
        return Path(self.results_dir) / "runs"

    def options(self) -> EvaluatorOptions:
        return EvaluatorOptions(workers=self.workers)


@dataclass(frozen=True)
class Variant:
    """One kind of study evolution: preset, sensory leaves on or off, training slopes, and budget.

    slopes None keeps the preset's; population, generations and episode None take the StudyConfig's.
    """

    preset: str
    feedback: bool
    slopes: tuple[float, ...] | None = None
    population: int | None = None
    generations: int | None = None
    episode: float | None = None
    slope_task: bool = False        # seeds from StudyConfig.slope_seeds (these runs cost 3x per genome)
    seeds: int | None = None        # at most this many seeds, whatever the StudyConfig asks
    fall_penalty: float | None = None         # None: the preset's (see symgait.walking)
    early_fall_penalty: float | None = None
    seed_gait: str = "baseline"               # the hand-tuned gait seeded (symgait.walking.HAND_TUNED)
    aggregate: str | None = None              # None: the mean over the slopes (see symgait.walking)
    scaled_inputs: bool = False               # sensory leaves read input / typical magnitude
    variation: tuple[tuple[str, float], ...] = ()  # operator weights replacing the preset's

    def budget(self, config: "StudyConfig") -> tuple[int, int, float]:
        return (self.population or config.population, self.generations or config.generations,
                self.episode or config.episode)

    def own_budget_note(self, kind: str, config: "StudyConfig") -> str | None:
        """A table note for a variant whose budget differs from the StudyConfig's, else None."""
        population, generations, episode = self.budget(config)
        if (population, generations, episode) == (config.population, config.generations, config.episode):
            return None
        penalty = (f", fall penalty {self.fall_penalty:g} m + {self.early_fall_penalty or 0:g} m x fraction of "
                   "the episode lost" if self.fall_penalty is not None else "")
        slopes = ", ".join(f"{x:g}" for x in self.slopes or ())
        seeded = f", seeded with {self.seed_gait}" if self.seed_gait != "baseline" and config.seed_baseline else ""
        worst = ", scored by the worst slope" if self.aggregate == "min" else ""
        extra = "".join(f", {name} mutation weight {w:g}" for name, w in self.variation)
        if self.scaled_inputs:
            extra += ", sensory inputs scaled to their typical magnitude"
        return (f"{kind}: its own budget, population {population}, {generations} generations, "
                f"{episode:g} s episodes on {slopes} degrees{penalty}{seeded}{worst}{extra}.")


# The range pair is trained on both ends of the sweep, with episodes as long as the comparison's (10 s and
# 15 s let gaits through that fall after 13 s and 24 s) and a larger budget, the same for both, so that the
# open-loop control gets the same chance. One seed each: a pair costs about 45 minutes on 2 cores.
# A fall must cost more than 30 s of walking gains (3 m = 0.1 m/s for 30 s), and falling early more
# than falling late, or the search trades the +10 degree slope for speed on the other two.
_RANGE_SLOPES = (-10.0, 0.0, 10.0)
_SHORT_SLOPES = (-16.0, 0.0, 10.0)
_EDGE_SLOPES = (-15.0, 0.0, 10.0)
_RANGE = dict(population=32, generations=16, episode=30.0, slope_task=True, seeds=1, fall_penalty=3.0,
              early_fall_penalty=1.5)
_GROW = dict(_RANGE, seed_gait="cpg-short", aggregate="min", variation=(("insertion", 0.15),))
_REFLEX = dict(_RANGE, seeds=2, seed_gait="cpg-short", aggregate="min", fall_penalty=0.3, early_fall_penalty=0.0)
KINDS: dict[str, Variant] = {
    "open": Variant("flat", False),
    "feedback": Variant("flat", True),
    "slopefb": Variant("slope", True, slope_task=True),                       # -6, 0, +6 degrees
    "widefb": Variant("slope", True, (-10.0, 0.0, 8.0), slope_task=True),     # beyond the CPG's uphill limit
    "rangeopen": Variant("slope", False, _RANGE_SLOPES, **_RANGE),
    "rangefb": Variant("slope", True, _RANGE_SLOPES, **_RANGE),
    # The short-step pair starts from the open-loop gait that walks -14..+10 (cpg-short) and is trained
    # just beyond its downhill end, where hand-tuned pitch feedback walks (cpg-short-fb, -16..+10) and
    # the open-loop gait falls: can the search find feedback that widens the range, and the open-loop
    # control an open-loop way to the same?
    "shortopen": Variant("slope", False, _SHORT_SLOPES, **_RANGE, seed_gait="cpg-short"),
    "shortfb": Variant("slope", True, _SHORT_SLOPES, **_RANGE, seed_gait="cpg-short"),
    # The same scored by the worst of the three slopes: sliding fast down -16 degrees no longer pays for
    # falling on +10 (shortfb-s0's best does just that).
    "robustopen": Variant("slope", False, _SHORT_SLOPES, **_RANGE, seed_gait="cpg-short", aggregate="min"),
    "robustfb": Variant("slope", True, _SHORT_SLOPES, **_RANGE, seed_gait="cpg-short", aggregate="min"),
    # And at -15 degrees, where the short-step CPG falls late (17 s) and a pitch term of one genome leaf
    # (0.15*pitch on the hip) already walks: within the search's easy reach.
    "edgeopen": Variant("slope", False, _EDGE_SLOPES, **_RANGE, seed_gait="cpg-short", aggregate="min"),
    "edgefb": Variant("slope", True, _EDGE_SLOPES, **_RANGE, seed_gait="cpg-short", aggregate="min"),
    # The edge pair again with a search that can add a term in one step: insertion mutation grows a formula
    # by a term and keeps the rest, whereas the other operators replace what they touch, so that the seed
    # could not gain the one pitch leaf on hip pitch (0.15*pitch in radians) that walks -15 degrees without
    # losing a term it needs. Insertion also serves the open-loop control, so the pair stays matched.
    "growopen": Variant("slope", False, _EDGE_SLOPES, **_GROW),
    "growfb": Variant("slope", True, _EDGE_SLOPES, **_GROW),
    # And with sensory leaves in units of each input's typical magnitude (symgait.walking.FEEDBACK_SCALES),
    # so that constants in [-1, 1] are useful gains for every input (cop_x in metres is 0.1 at most, pitch
    # in radians 0.3). The lone pitch leaf is then a gain of 0.5, which falls on -15 degrees after 20 s;
    # 0.15 and 0.3 walk it, and so does 1.0 at -16, where 0.5 falls after 11 s.
    "scaledfb": Variant("slope", True, _EDGE_SLOPES, **_GROW, scaled_inputs=True),
    # Why the searches above stand still: with the worst slope as fitness and a fall costing 3 m or more, standing
    # (score 0) beats every gait that falls, and on -16 degrees pitch feedback on the hip delays the fall (from 4 s
    # to 15-22 s at gains 0.6-1.1) long before it walks 30 s (0.7, 0.9, 1.0, 1.2, 1.3), so no gradient leads from
    # the seed to a feedback gait through gaits that score above standing still. The reflex pair trains on
    # -16, 0 and +10 degrees with a fall costing 0.3 m: there, the distance walked before a late fall outscores
    # standing. The feedback run adds the reflex mutation (f + c*s for a random input s, an ERC gain c) to
    # insertion, with scaled inputs (a gain of 0.7 rad/rad on pitch is then 1.4 in genome units, within reach
    # of constant perturbation); its open-loop control has insertion, and no sensory input to make a reflex of.
    "reflexopen": Variant("slope", False, _SHORT_SLOPES, **_REFLEX, variation=(("insertion", 0.15),)),
    "reflexfb": Variant("slope", True, _SHORT_SLOPES, **_REFLEX, scaled_inputs=True,
                        variation=(("insertion", 0.15), ("reflex", 0.3))),
}
ALL_KINDS = tuple(KINDS)
SLOPE_TASK_KINDS = tuple(k for k, v in KINDS.items() if v.slope_task)


def kind_of(controller: str) -> str | None:
    """The variant of a study controller name ``<kind>-s<seed>``; None for the baseline and references."""
    kind, sep, seed = controller.rpartition("-s")
    return kind if sep and seed.isdigit() and kind in KINDS else None


def variant_settings(config: "StudyConfig", kind: str, seed: int) -> "EvolveSettings":
    """The settings of a new study evolution of this kind and seed (``config`` gives the budget
    and whether runs are seeded)."""
    variant = KINDS[kind]
    population, generations, episode = variant.budget(config)
    return settings_from_preset(variant.preset, population=population, generations=generations,
                                seed=seed, feedback=variant.feedback, duration=episode,
                                seed_with_baseline=config.seed_baseline, slopes=variant.slopes,
                                fall_penalty=variant.fall_penalty, early_fall_penalty=variant.early_fall_penalty,
                                seed_gait=variant.seed_gait if config.seed_baseline else None,
                                aggregate=variant.aggregate, scaled_inputs=variant.scaled_inputs,
                                variation=dict(variant.variation) or None,
                                # the study's runs were made by the untyped engine that rounds constants,
                                # every episode run whole
                                grammar="none", round_offspring=True, early_stop=False)

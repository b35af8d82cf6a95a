"""What a gait's feedback does: each sensory pathway held at a constant, and the walking rate again.

A gait evolved with sensory leaves may keep terms that do nothing: on flat ground a gait that walks
does not need its sensors, and the GP keeps a harmless reflex as readily as a useful one. So "this
gait uses feedback" is a claim about rates: hold an input at the value it has while the gait walks
(its mean over a reference episode, after the ramp), score the gait again on the same randomised
worlds, and compare. A gait needs its sensors when it walks with them and no longer walks with all
of them held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from symgait.walking._gait import FormulaController, GaitSpec
from symgait.walking._inputs import FEEDBACK_SOURCES
from symgait.walking._criterion import WALKING, WalkingCriterion
from symgait.walking._rates import EpisodeRate, run_rate

__all__ = ["ALL_HELD", "WITH_SENSORS", "Ablation", "held_means", "input_means", "ablate"]

WITH_SENSORS = "with sensors"
ALL_HELD = "all inputs held"
# Held values are rounded to this many decimals, so that the --fix-input options printed with an
# ablation reproduce its figures when typed.
HELD_DECIMALS = 4


def held_means(spec: GaitSpec, timeseries, *, settle: float = 3.0) -> dict[str, float]:
    """Each input the gait reads, its mean over a recorded episode's ticks after ``settle`` seconds (all
    of them when it fell during the stand and the ramp), in the left leg's view, as
    ``GaitSpec.with_inputs_fixed`` takes it; a mean that is not finite reads 0."""
    settled = timeseries[timeseries["t"] > settle]
    if settled.empty:
        settled = timeseries
    means = {}
    for name in spec.feedback_inputs:
        value = float(settled[FEEDBACK_SOURCES[name][0]].mean())
        means[name] = value if math.isfinite(value) else 0.0
    return means


def input_means(spec: GaitSpec, config, duration: float, *, seed: int = 0, settle: float = 3.0) -> dict[str, float]:
    """Each input the gait reads, averaged over one recorded episode (the first world of ``seed``)
    after ``settle`` seconds (``held_means``), rounded; each leg reads the held value in its own view."""
    if not spec.feedback_inputs:
        return {}
    rate = run_rate(FormulaController(spec), config, duration, episodes=1, seed=seed, record=True)
    series = rate.results[0].timeseries
    if series is None or series.empty:
        raise ValueError("the reference episode recorded no time series (it ended at once)")
    return {name: round(value, HELD_DECIMALS) for name, value in held_means(spec, series, settle=settle).items()}


@dataclass(frozen=True)
class Ablation:
    """A gait's walking rates with its sensors, with each input held alone, and with all held.

    held: input -> the constant it was held at; rates: WITH_SENSORS, each input name and ALL_HELD
    -> the EpisodeRate on the same worlds (ALL_HELD is absent when the gait reads one input, whose
    row is the same ablation)."""

    held: dict[str, float]
    rates: dict[str, EpisodeRate]

    @property
    def needs_sensors(self) -> bool:
        """It walks with its sensors and not with every input held."""
        if not self.held:
            return False
        everything = self.rates.get(ALL_HELD) or self.rates[next(iter(self.held))]
        return self.rates[WITH_SENSORS].walks and not everything.walks

    def fix_input_options(self, names=None) -> str:
        """The ``symgait simulate`` options that reproduce one row (default: all inputs held)."""
        names = self.held if names is None else names
        return " ".join(f"--fix-input {n}={self.held[n]!r}" for n in names)  # repr: typed, the same float

    def rows(self) -> list[dict]:
        """One dict per rate: its label, the inputs held (name -> value), the walking figures."""
        out = []
        for label, rate in self.rates.items():
            names = () if label == WITH_SENSORS else (tuple(self.held) if label == ALL_HELD else (label,))
            out.append({"label": label, "held": {n: self.held[n] for n in names},
                        "fix_input": self.fix_input_options(names), **rate.row()})
        return out


def ablate(spec: GaitSpec, config, duration: float, *, episodes: int, seed: int = 0,
           values: dict[str, float] | None = None, criterion: WalkingCriterion = WALKING) -> Ablation:
    """Score ``spec`` on ``episodes`` randomised worlds of ``seed``: with its sensors, with each input
    it reads held alone, and with all held. values: input -> held constant, for some or all of the
    inputs (the others: ``input_means`` over the first of those worlds); an open-loop gait and an
    unread input are refused (ValueError) before any episode."""
    names = spec.feedback_inputs
    if not names:
        raise ValueError("the gait reads no feedback input: an open-loop gait has no sensor to hold")
    values = dict(values or {})
    unread = sorted(set(values) - set(names))
    if unread:
        raise ValueError(f"the gait does not read {', '.join(unread)}; it reads {', '.join(names)}")
    means = input_means(spec, config, duration, seed=seed) if set(names) - set(values) else {}
    held = {n: float(values[n]) if n in values else means[n] for n in names}

    def rate(fixed: dict[str, float]) -> EpisodeRate:
        gait = spec.with_inputs_fixed(fixed) if fixed else spec
        return run_rate(FormulaController(gait), config, duration, episodes=episodes, seed=seed,
                        criterion=criterion)

    rates = {WITH_SENSORS: rate({})}
    for name in held:
        rates[name] = rate({name: held[name]})
    if len(held) > 1:
        rates[ALL_HELD] = rate(held)
    return Ablation(held, rates)

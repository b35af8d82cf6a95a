"""``symgait bench search``: search methods compared at one episode budget.

Methods (each from scratch and seeded with the hand-tuned CPG, ``symgait.walking.BASELINE``):

* ``gp``: this engine, with the motion grammar (where the GP has it), CMA-ES constant tuning and
  the multi-fidelity screen;
* ``gp-plain``: the unconstrained engine: untyped trees, constants rounded by every variation
  (where the GP has the switch), no tuning, no screen;
* ``cma-cpg``: the parametric peer, CMA-ES (``cmaes``) on the CPG's seven parameters with the stride
  duration fixed; from scratch its mean starts at a random point of the parameter box.

Every method trains on flat ground with episodes of ``duration`` seconds and stops at the first
generation that reaches ``budget`` episodes (a screen episode counts its share of a full one, see
``symgait.evolution._screening``). After every generation the best gait so far is noted; once all
runs are done, each distinct one is validated on a 30 s flat episode (validation episodes are a
measurement and not part of any budget). Per method:

* ``success_rate``: seeds whose final best gait walks the validation episode without falling at
  >= the hand-tuned CPG's velocity (measured in the same validation episode);
* ``median_best_velocity``: of the final best gaits in validation, a gait that falls counting 0
  (the per-run list keeps its velocity up to the fall);
* ``episodes_to_walking``: per seed, the episodes spent when the best gait so far first walked
  (>= 1 cm/s, no fall, in validation); None if it never did; the median over the seeds that did.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from symgait.evaluation import EvalFailure, make_evaluator
from symgait.gp import FAILED, GPEngine, Score, evolve
from symgait.gp._tuning import ConstantTuner
from symgait.walking import (BASELINE, WALKING_VELOCITY, CPGParams, GaitSpec, baseline_spec, gait_from_formulas,
                             genome_from_gait, make_task)

from ._fitness import evaluate_gait
from ._screening import ScreenedMap
from ._settings import settings_from_preset

__all__ = ["SearchBenchConfig", "bench_search", "search_markdown", "METHODS", "STARTS", "CPG_BOUNDS"]

METHODS = ("gp", "gp-plain", "cma-cpg")
STARTS = ("scratch", "cpg")
# The CPG parameters the peer tunes (the stride duration stays at the CPG's) and their box.
CPG_BOUNDS = {"crouch": (0.0, 0.8), "lean": (-0.2, 0.3), "balance": (0.0, 0.4), "flexion": (0.0, 0.5),
              "flexion_phase": (0.0, 2 * math.pi), "compass": (0.0, 0.3), "compass_phase": (0.0, 2 * math.pi)}


@dataclass(frozen=True)
class SearchBenchConfig:
    seeds: int = 3
    budget: float = 300.0
    duration: float = 10.0
    validation: float = 30.0
    population: int = 16
    screen: float | None = None  # None: a third of the episode
    cma_sigma: float = 0.15      # of the peer, in units of each parameter's range
    methods: tuple[str, ...] = METHODS
    starts: tuple[str, ...] = STARTS
    workers: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "methods", tuple(self.methods))
        object.__setattr__(self, "starts", tuple(self.starts))
        for name, value, low in (("seeds", self.seeds, 1), ("population", self.population, 2)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"--{name} must be an integer >= {low}, got {value!r}")
        for name in ("budget", "duration", "validation", "cma_sigma"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"--{name.replace('_', '-')} must be a positive number, got {value!r}")
        if self.screen is not None and not (math.isfinite(self.screen) and 0 < self.screen < self.duration):
            raise ValueError(f"--screen must be a number of seconds in (0, --duration), got {self.screen!r}")
        for name, given, known in (("methods", self.methods, METHODS), ("starts", self.starts, STARTS)):
            bad = [m for m in given if m not in known]
            if bad or not given:
                raise ValueError(f"--{name} takes a comma-separated list of {', '.join(known)}, got {','.join(given)!r}")

    @property
    def screen_seconds(self) -> float:
        return self.screen if self.screen is not None else self.duration / 3


# -- what the workers run ---------------------------------------------------------------------------

def cpg_params(x) -> CPGParams:
    return BASELINE.replace(**{name: float(v) for name, v in zip(CPG_BOUNDS, x)})


class CPGFitness:
    """params vector -> (fitness, metrics) of the CPG on the task (picklable for the workers)."""

    def __init__(self, task):
        self.task = task

    def __call__(self, x):
        fitness, metrics, results = evaluate_gait(self.task, baseline_spec(cpg_params(x)))
        metrics["cost"] = float(len(results))
        return fitness, metrics


class Validate:
    """(formulas, posture, stride duration) -> the gait's metrics on the validation episode.

    Plain data, not a GaitSpec: a spec's read-only mappings do not pickle to the workers.
    """

    def __init__(self, task):
        self.task = task

    def __call__(self, item):
        formulas, posture, stride = item
        return evaluate_gait(self.task, GaitSpec(formulas=formulas, posture=posture, stride_duration=stride))[1]


def _plain_spec(spec) -> tuple:
    return dict(spec.formulas), dict(spec.posture), float(spec.stride_duration)


def _mapper(evaluator):
    def run(fn, items):
        out = evaluator.map(fn, list(items))
        return [Score(FAILED, {"error": r.reason}) if isinstance(r, EvalFailure) else r for r in out]
    return run


# -- the methods ------------------------------------------------------------------------------------

def _gp_config(gp, plain: bool):
    """The engine's configuration as the method wants it, for the switches this GP has."""
    prim_fields = {f.name for f in fields(gp.primitives)}
    if "grammar" in prim_fields:
        gp = replace(gp, primitives=replace(gp.primitives, grammar="none" if plain else "motion"))
    if "round_offspring" in {f.name for f in fields(gp)}:
        gp = replace(gp, round_offspring=plain)
    return gp


def _run_gp(config: SearchBenchConfig, seed: int, start: str, plain: bool, run_map) -> tuple[list, dict]:
    settings = settings_from_preset("flat", population=config.population, duration=config.duration,
                                    budget=config.budget, seed=seed, seed_gait="baseline" if start == "cpg" else None,
                                    screen=None if plain else config.screen_seconds, tune=not plain)
    gp = _gp_config(settings.gp, plain)
    task = settings.task
    initial = [genome_from_gait(task, baseline_spec())] if start == "cpg" else []
    tuner = None if settings.tuning is None else ConstantTuner(config=settings.tuning, seed=seed)
    engine = GPEngine(config=gp, seed=seed, initial=initial, tuner=tuner)
    evaluate = ScreenedMap(run_map, task, settings.screen) if settings.screen else run_map
    trace = []  # (episodes spent, best gait so far)

    def note(eng, stats):
        best = eng.best
        if best is not None:
            spec = gait_from_formulas(task, [best.genome[d] for d in task.evolved_dofs])
            trace.append((eng.cost, spec, bool(best.metrics.get("fell", True))))

    from symgait.evolution._fitness import GaitFitness

    evolve(GaitFitness(task), generations=settings.generations, engine=engine, evaluator=evaluate,
           callback=note, budget=config.budget)
    best = engine.best
    info = {"episodes": engine.cost, "generations": engine.generation,
            "training_fitness": None if best is None else best.fitness,
            "formulas": None if best is None else {d: str(best.genome[d]) for d in task.evolved_dofs},
            "tuned": sum(s.tuned for s in engine.history),
            "tuning_evaluations": sum(s.tuning_evaluations for s in engine.history)}
    return trace, info


def _box() -> tuple[np.ndarray, np.ndarray]:
    """CPG_BOUNDS, widened where needed so that the hand-tuned CPG lies inside with a margin."""
    lo = np.array([b[0] for b in CPG_BOUNDS.values()])
    hi = np.array([b[1] for b in CPG_BOUNDS.values()])
    cpg, margin = np.array([getattr(BASELINE, n) for n in CPG_BOUNDS]), 0.05 * (hi - lo)
    return np.minimum(lo, cpg - margin), np.maximum(hi, cpg + margin)


def _run_cma(config: SearchBenchConfig, seed: int, start: str, run_map) -> tuple[list, dict]:
    from cmaes import CMA

    task = make_task("flat", duration=config.duration, posture=dict(baseline_spec().posture),
                     stride_duration=BASELINE.stride_duration)
    lo, hi = _box()
    if start == "cpg":
        u0 = (np.array([getattr(BASELINE, n) for n in CPG_BOUNDS]) - lo) / (hi - lo)
    else:
        u0 = np.random.default_rng(seed).uniform(0.0, 1.0, len(lo))
    # CMA-ES in the unit box, so one step size suits every parameter
    cma = CMA(mean=u0, sigma=config.cma_sigma, bounds=np.array([[0.0, 1.0]] * len(lo)), seed=seed)
    fn, spent, best, trace = CPGFitness(task), 0.0, (-math.inf, None, True), []
    while spent < config.budget:
        us = [cma.ask() for _ in range(cma.population_size)]
        xs = [lo + u * (hi - lo) for u in us]
        scores = run_map(fn, [x.tolist() for x in xs])
        fits = []
        for x, s in zip(xs, scores):
            f = float(s[0]) if math.isfinite(float(s[0])) else -1e6
            spent += float(s[1].get("cost", 1.0))
            fits.append(f)
            if f > best[0]:
                best = (f, x, bool(s[1].get("fell", True)))
        cma.tell([(u, -f) for u, f in zip(us, fits)])
        trace.append((spent, baseline_spec(cpg_params(best[1])), best[2]))
    params = cpg_params(best[1])
    info = {"episodes": spent, "generations": len(trace), "training_fitness": best[0],
            "params": {n: round(getattr(params, n), 4) for n in CPG_BOUNDS}}
    return trace, info


# -- the bench --------------------------------------------------------------------------------------

def bench_search(config: SearchBenchConfig, *, log=None) -> dict:
    """Run every method x start x seed; the per-method summary and every run (see the module docstring)."""
    t0 = time.perf_counter()
    evaluator = make_evaluator(workers=config.workers, timeout=60.0 + 20.0 * max(config.duration, config.validation))
    run_map = _mapper(evaluator)
    validation = make_task("flat", duration=config.validation)
    try:
        (cpg,) = run_map(Validate(validation), [_plain_spec(baseline_spec())])
        if not isinstance(cpg, dict):
            raise RuntimeError(f"the hand-tuned CPG's validation episode failed: {cpg[1].get('error')}")
        cpg_velocity = float(cpg.get("velocity") or 0.0)
        runs = []
        for method in config.methods:
            for start in config.starts:
                for seed in range(config.seeds):
                    t = time.perf_counter()
                    if method == "cma-cpg":
                        trace, info = _run_cma(config, seed, start, run_map)
                    else:
                        trace, info = _run_gp(config, seed, start, method == "gp-plain", run_map)
                    runs.append({"method": method, "start": start, "seed": seed, "trace": trace, **info,
                                 "seconds": time.perf_counter() - t})
                    if log:
                        log(f"{method} {start} seed {seed}: {info['episodes']:.0f} episodes, "
                            f"{time.perf_counter() - t:.0f} s")
        _validate(runs, run_map, validation, cpg_velocity)
    finally:
        evaluator.close()
    summary = {}
    for method in config.methods:
        for start in config.starts:
            mine = [r for r in runs if r["method"] == method and r["start"] == start]
            walked = [r["episodes_to_walking"] for r in mine if r["episodes_to_walking"] is not None]
            summary[f"{method}/{start}"] = {
                "seeds": len(mine),
                "success_rate": sum(r["success"] for r in mine) / len(mine),
                "median_best_velocity": statistics.median(0.0 if r["best_fell"] else r["best_velocity"]
                                                          for r in mine),
                "walking_seeds": len(walked),
                "median_episodes_to_walking": statistics.median(walked) if walked else None,
                "median_episodes": statistics.median(r["episodes"] for r in mine)}
    return {"config": asdict(config), "screen_seconds": config.screen_seconds,
            "cpg_velocity": cpg_velocity, "summary": summary, "runs": runs,
            "wall_seconds": time.perf_counter() - t0}


def _validate(runs: list, run_map, task, cpg_velocity: float) -> None:
    """Validate each distinct best-so-far gait once; fill in success, velocity, episodes to walking.

    A gait that fell in its training episode is validated only if it is a run's final best: on a
    deterministic simulation the validation's first seconds are the training episode, so it falls again
    (with randomised episodes this skips a few that might not).
    """
    specs, index = [], {}
    for r in runs:
        keys = []
        for i, (_, spec, fell) in enumerate(r["trace"]):
            key = repr(sorted((d, str(e)) for d, e in spec.formulas.items())) + repr(sorted(spec.posture.items()))
            if fell and i < len(r["trace"]) - 1:
                key = None
            elif key not in index:
                index[key] = len(specs)
                specs.append(spec)
            keys.append(key)
        r["_keys"] = keys
    metrics = run_map(Validate(task), [_plain_spec(s) for s in specs])
    for r in runs:
        checks = []
        for (spent, _, _), key in zip(r["trace"], r.pop("_keys")):
            m = metrics[index[key]] if key is not None else {"fell": True}
            m = m if isinstance(m, dict) else {}
            v = float(m.get("velocity") or 0.0)
            checks.append((spent, v, bool(m.get("fell", True)) or bool(m.get("invalid"))))
        first = next((spent for spent, v, fell in checks if not fell and v >= WALKING_VELOCITY), None)
        final = checks[-1] if checks else (0.0, 0.0, True)
        r.update(best_velocity=final[1], best_fell=final[2], episodes_to_walking=first,
                 success=(not final[2]) and final[1] >= cpg_velocity)
        r["trace"] = [{"episodes": spent, "velocity": v, "fell": fell} for spent, v, fell in checks]


def search_markdown(result: dict, command: str) -> str:
    """The summary as a markdown table, with the command that made it."""
    c = result["config"]
    lines = [f"Command: `{command}`\n",
             f"Seeds 0..{c['seeds'] - 1}, budget {c['budget']:g} episodes of {c['duration']:g} s (screen "
             f"{result['screen_seconds']:g} s), population {c['population']}, validation {c['validation']:g} s on "
             f"flat ground; the hand-tuned CPG validates at {result['cpg_velocity']:.4f} m/s. "
             f"Wall time {result['wall_seconds'] / 60:.0f} min.\n",
             "| method | start | success rate | median best velocity (m/s) | seeds that walked | "
             "median episodes to walking | median episodes used |",
             "|---|---|---|---|---|---|---|"]
    for name, s in result["summary"].items():
        method, start = name.split("/")
        to_walk = "-" if s["median_episodes_to_walking"] is None else f"{s['median_episodes_to_walking']:.0f}"
        lines.append(f"| {method} | {start} | {s['success_rate']:.2f} | {s['median_best_velocity']:.4f} | "
                     f"{s['walking_seeds']}/{s['seeds']} | {to_walk} | {s['median_episodes']:.0f} |")
    lines.append("\nPer run (best gait in validation):\n")
    lines.append("| method | start | seed | episodes | velocity (m/s) | fell | episodes to walking |")
    lines.append("|---|---|---|---|---|---|---|")
    for r in result["runs"]:
        to_walk = "-" if r["episodes_to_walking"] is None else f"{r['episodes_to_walking']:.0f}"
        lines.append(f"| {r['method']} | {r['start']} | {r['seed']} | {r['episodes']:.0f} | "
                     f"{r['best_velocity']:.4f} | {'yes' if r['best_fell'] else 'no'} | {to_walk} |")
    return "\n".join(lines) + "\n"

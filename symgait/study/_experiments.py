"""The study: hand-tuned CPG against evolved open-loop and feedback gaits, on flat ground, slopes and a course.

Each experiment is one function that writes its tables (CSV and Markdown), plots and the command that
made them into ``results/<experiment>/``; the evolution runs it needs live in ``results/runs/`` and are
reused (or resumed from their checkpoint) when they already exist, so an interrupted study continues
where it stopped and a finished one re-renders its tables without evolving again.

Controllers: ``baseline`` and the other hand-tuned gaits of ``symgait.walking.HAND_TUNED``, and ``<kind>-s<k>``,
the best of the study evolution of that kind and seed k (``symgait.study._variants``: flat ground without and
with feedback, slope tasks, and the matched open-loop / feedback pairs with budgets of their own).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from symgait.evolution import gait_from_run, load_run, markdown_table, resume_run, start_run
from symgait.report import plain
from symgait.runs import CHECKPOINT_FILE, RESULTS_CSV, atomic_write_text, is_run_dir
from symgait.serialize import gait_from_dict, gait_to_dict
from symgait.study._variants import ALL_KINDS, KINDS, SLOPE_TASK_KINDS, StudyConfig, Variant, kind_of, variant_settings
from symgait.walking import FormulaController, GaitSpec, walked

__all__ = ["EXPERIMENTS", "run_flat", "run_slopes", "run_slope_evolution", "run_course", "run_functional", "run_export",
           "run_rates", "study_controllers", "episode_row", "SLOPES"]

SLOPES = tuple(float(s) for s in range(-10, 11, 2))


def _evolved(config: StudyConfig, kind: str, seed: int, progress=None) -> Path:
    """The run directory of one study evolution, evolving or resuming it as needed."""
    run_dir = config.runs_dir / f"{kind}-s{seed}"
    evolved = True
    if is_run_dir(run_dir) and (run_dir / CHECKPOINT_FILE).is_file():
        state = load_run(run_dir)
        evolved = state.engine.generation < state.settings.generations
        if evolved:
            resume_run(run_dir, options=config.options(), progress=progress)
    else:
        settings = variant_settings(config, kind, seed)
        if run_dir.exists() and not any(run_dir.iterdir()):
            run_dir.rmdir()
        start_run(settings, run_dir, options=config.options(), progress=progress)
    if evolved or not (run_dir / RESULTS_CSV).is_file():  # a finished run keeps its results
        from symgait.evolution import finish_run

        finish_run(load_run(run_dir))
    return run_dir


def _seeds(config: StudyConfig, kind: str) -> range:
    variant = KINDS[kind]
    n = config.slope_seeds if variant.slope_task else config.seeds
    return range(min(n, variant.seeds or n))


def study_controllers(config: StudyConfig, kinds=("open", "feedback"), progress=None, *,
                      references: bool = False) -> dict[str, GaitSpec]:
    """name -> GaitSpec of the baseline (with references, also the other hand-tuned gaits: the short-step
    CPG and its pitch-feedback variant) and the best of every evolution of the given kinds."""
    from symgait.walking import HAND_TUNED, hand_tuned_spec

    names = HAND_TUNED if references else ("baseline",)
    specs = {name: hand_tuned_spec(name) for name in names}
    for kind in kinds:
        for seed in _seeds(config, kind):
            spec, _ = gait_from_run(_evolved(config, kind, seed, progress), rank=1)
            specs[f"{kind}-s{seed}"] = replace(spec, name=f"{kind}-s{seed}")
    return specs


def _stride_cv(result) -> float | None:
    """Coefficient of variation of same-foot touchdown intervals: the regularity of the gait's timing."""
    from symgait.sim._metrics import gait_events

    ts = result.timeseries
    if ts is None or len(ts) < 3:
        return None
    events = gait_events(ts["t"].to_numpy(), ts[["clear_l", "clear_r"]].to_numpy(),
                         ts[["sole_x_l", "sole_x_r"]].to_numpy(), settle_time=3.0)
    gaps = np.concatenate([np.diff(t) for t in events.touchdown_t])
    return float(gaps.std() / gaps.mean()) if gaps.size >= 2 and gaps.mean() > 0 else None


EPISODE_KEYS = ("distance", "velocity", "lateral_drift", "heading_change", "heading_drift", "fell", "fall_time",
                "invalid", "stride_duration", "stride_length", "duty_factor", "swing_clearance", "step_count",
                "alternation", "step_frequency", "energy", "cost_of_transport")


def episode_row(name: str, result, stride_duration: float | None = None) -> dict:
    """One episode as a table row: its metrics, and the controller's stride duration (s), which the
    walking criterion holds the measured one to (``gait_stride_duration``; None: not checked)."""
    return {"controller": name, **{k: plain(getattr(result, k)) for k in EPISODE_KEYS},
            "stride_cv": _stride_cv(result), "gait_stride_duration": stride_duration}


def _episode_job(item) -> dict:
    """Worker: one controller on one world (picklable plain data in, plain row out)."""
    name, gait, world, duration, extra = item
    from symgait.sim import WorldConfig, run_episode

    controller = FormulaController(gait_from_dict(gait))
    result = run_episode(controller, WorldConfig(**world), duration)
    return {**episode_row(name, result, controller.stride_duration), **extra}


def _evaluate(config: StudyConfig, jobs: list) -> pd.DataFrame:
    from symgait.evaluation import EvalFailure, make_evaluator

    with make_evaluator(workers=config.workers, timeout=600.0) as evaluator:
        rows = evaluator.map(_episode_job, jobs)
    out = []
    for job, row in zip(jobs, rows):
        if isinstance(row, EvalFailure):
            row = {"controller": job[0], "invalid": f"evaluation failed: {row.reason}", **job[4]}
        out.append(row)
    return pd.DataFrame(out)


def _write(directory: Path, name: str, table: pd.DataFrame, command: str, config: StudyConfig,
           note: str = "") -> list[Path]:
    """The table as CSV and as Markdown headed by its command, budget and ``note``."""
    directory.mkdir(parents=True, exist_ok=True)
    csv, md = directory / f"{name}.csv", directory / f"{name}.md"
    atomic_write_text(csv, table.to_csv(index=False))
    head = (f"Command: `{command}`  \n" + (f"{note}  \n" if note else "")
            + f"Budget: seeds 0..{config.seeds - 1} (slope task 0..{config.slope_seeds - 1}), "
            f"population {config.population}, "
            f"{config.generations} generations, {config.episode:g} s evolution episodes, "
            f"{config.evaluation:g} s evaluation episodes.")
    kinds = {kind_of(str(n)) for n in table["controller"]} if "controller" in table else set()
    for kind, variant in KINDS.items():
        own = variant.own_budget_note(kind, config) if kind in kinds else None
        if own:
            head += "  \n" + own
    atomic_write_text(md, head + "\n\n" + markdown_table(table) + "\n")
    return [csv, md]


def _command(experiment: str, config: StudyConfig) -> str:
    return (f"symgait study {experiment} --seeds {config.seeds} --slope-seeds {config.slope_seeds} "
            f"--population {config.population} "
            f"--generations {config.generations} --episode {config.episode:g} --evaluation {config.evaluation:g}"
            + ("" if config.seed_baseline else " --from-scratch"))


def _readable_formulas(spec: GaitSpec) -> dict[str, str]:
    """Leg DOF -> simplified formula with rounded constants (reading only; the gaits run unrounded)."""
    import sympy

    from symgait.gp import simplify_for_report
    from symgait.robot import LEG_DOFS

    return {dof: sympy.sstr(simplify_for_report(spec.formula(dof), timeout=2.0), full_prec=False)
            for dof in LEG_DOFS if dof in spec.formulas}


def run_flat(config: StudyConfig, progress=None) -> list[Path]:
    """Experiment 1: every controller on flat ground, with gait figures and timing regularity."""
    specs = study_controllers(config, progress=progress)
    jobs = [(name, gait_to_dict(spec), {}, config.evaluation, {}) for name, spec in specs.items()]
    table = _evaluate(config, jobs)
    directory = Path(config.results_dir) / "flat"
    paths = _write(directory, "flat", table, _command("flat", config), config)
    rows = [{"controller": name, **_readable_formulas(spec)} for name, spec in specs.items()]
    paths += _write(directory, "formulas", pd.DataFrame(rows), _command("flat", config), config)
    return paths


def _walked(row) -> bool:
    """A table row's episode walked by the walking criterion (``symgait.walking.judge``), held to the
    row's ``gait_stride_duration``; a row without gait figures (a lost evaluation) does not walk."""
    stride = row.get("gait_stride_duration") if isinstance(row, dict) else getattr(row, "gait_stride_duration", None)
    stride = None if stride is None or stride != stride else float(stride)
    return walked(row, stride_duration=stride)


def _walkable_range(rows: pd.DataFrame) -> tuple[float | None, float | None]:
    """The interval of consecutive walked slopes around 0 (or around the walked slope nearest to 0)."""
    ok = {float(r.slope): _walked(r) for r in rows.itertuples()}
    slopes = sorted(ok)
    walked = [s for s in slopes if ok[s]]
    if not walked:
        return None, None
    centre = min(walked, key=abs)
    i = slopes.index(centre)
    lo = hi = i
    while lo - 1 >= 0 and ok[slopes[lo - 1]]:
        lo -= 1
    while hi + 1 < len(slopes) and ok[slopes[hi + 1]]:
        hi += 1
    return slopes[lo], slopes[hi]


def _boundary_midpoints(rows: pd.DataFrame) -> list[float]:
    lo, hi = _walkable_range(rows)
    if lo is None:
        return []
    slopes = sorted(float(x) for x in rows["slope"])
    mids = []
    below = [x for x in slopes if x < lo]
    above = [x for x in slopes if x > hi]
    if below:
        mids.append((below[-1] + lo) / 2)
    if above:
        mids.append((hi + above[0]) / 2)
    return mids


SWEEP_LIMIT = 20.0  # degrees: the sweep follows a walked end this far at most


def _beyond_ends(rows: pd.DataFrame, step: float, limit: float = SWEEP_LIMIT) -> list[float]:
    """The next slopes past each end of the sweep that the walkable range reaches."""
    lo, hi = _walkable_range(rows)
    if lo is None:
        return []
    tested = [float(x) for x in rows["slope"]]
    out = []
    if hi == max(tested) and hi + step <= limit:
        out.append(hi + step)
    if lo == min(tested) and lo - step >= -limit:
        out.append(lo - step)
    return out


def run_slopes(config: StudyConfig, progress=None, *, kinds=ALL_KINDS,
               slopes=SLOPES, limit: float = SWEEP_LIMIT) -> list[Path]:
    """Experiment 2 (and 3's comparison): every controller on slopes; walkable range per controller.

    A slope counts as walked when its 30 s episode walks by the walking criterion (``symgait.walking.judge``).
    """
    from symgait.plots import plot_slope_sweep

    specs = study_controllers(config, kinds=kinds, progress=progress, references=True)

    def job(name, s):
        return (name, gait_to_dict(specs[name]), {"slope_deg": s}, config.evaluation, {"slope": s})

    table = _evaluate(config, [job(name, s) for name in specs for s in slopes])
    # A controller that walks an end of the sweep has its boundary beyond it: follow it there, so that
    # two gaits that both walk -10..+10 are not reported as equal when one of them walks further.
    step = slopes[1] - slopes[0] if len(slopes) > 1 else 2.0
    while True:
        more = [job(name, s) for name, rows in table.groupby("controller", sort=False)
                for s in _beyond_ends(rows, step, limit)]
        if not more:
            break
        table = pd.concat([table, _evaluate(config, more)], ignore_index=True)
    # Finer where the boundary lies: the midpoint between each side's last walked and first failed slope.
    fine = [job(name, mid) for name, rows in table.groupby("controller", sort=False)
            for mid in _boundary_midpoints(rows)]
    if fine:
        table = pd.concat([table, _evaluate(config, fine)], ignore_index=True)
        order = {name: i for i, name in enumerate(specs)}
        table = table.sort_values(["controller", "slope"], key=lambda c: c.map(order) if c.name == "controller"
                                  else c, kind="stable").reset_index(drop=True)
    directory = Path(config.results_dir) / "slopes"
    table["walked"] = [_walked(r) for r in table.itertuples()]
    # every figure the criterion reads, so that a row of the CSV can be judged again (``_walked``)
    paths = _write(directory, "slopes", table[["controller", "slope", "distance", "velocity", "fell", "fall_time",
                                               "lateral_drift", "invalid", "swing_clearance", "duty_factor",
                                               "step_count", "alternation", "stride_duration",
                                               "gait_stride_duration", "heading_change", "heading_drift",
                                               "step_frequency", "walked"]],
                   _command("slopes", config),
                   config)
    ranges = []
    for name, rows in table.groupby("controller", sort=False):
        lo, hi = _walkable_range(rows)
        ranges.append({"controller": name, "walks_from": lo, "walks_to": hi,
                       "width_deg": None if lo is None else hi - lo,
                       "slopes_walked": int(sum(_walked(r) for r in rows.itertuples()))})
    paths += _write(directory, "walkable_range", pd.DataFrame(ranges), _command("slopes", config), config)
    paths.append(plot_slope_sweep(table, directory / "slopes.png",
                                  {r["controller"]: (r["walks_from"], r["walks_to"]) for r in ranges}))
    return paths


def run_slope_evolution(config: StudyConfig, progress=None) -> list[Path]:
    """Experiment 3: evolve on the slope tasks (their comparison is in run_slopes), seed by seed so that
    an interrupted study has matched open-loop and feedback runs."""
    return [_evolved(config, kind, seed, progress) for seed in range(config.slope_seeds)
            for kind in SLOPE_TASK_KINDS if seed in _seeds(config, kind)]


def run_course(config: StudyConfig, progress=None) -> list[Path]:
    """Experiment 4: distance and falls on the up/flat/down course."""
    specs = study_controllers(config, kinds=ALL_KINDS, progress=progress, references=True)
    jobs = [(name, gait_to_dict(spec), {"course": "updown"}, config.evaluation, {}) for name, spec in specs.items()]
    table = _evaluate(config, jobs)
    return _write(Path(config.results_dir) / "course", "course",
                  table[["controller", "distance", "velocity", "fell", "fall_time", "lateral_drift", "invalid"]],
                  _command("course", config), config)


def run_functional(config: StudyConfig, progress=None) -> list[Path]:
    """Experiment 5: roll, pitch, CoM, CoP, foot loads and clearance of the best open-loop and feedback gaits."""
    from symgait.plots import plot_functional
    from symgait.sim import WorldConfig, run_episode

    flat_csv = Path(config.results_dir) / "flat" / "flat.csv"
    if not flat_csv.is_file():
        run_flat(config, progress)
    specs = study_controllers(config, progress=progress)
    chosen = {"baseline": specs["baseline"]}
    for kind in ("open", "feedback"):
        best = _best_of_flat(config, kind, include_falls=True)
        if best:
            chosen[best] = specs[best]
    results = {name: run_episode(FormulaController(spec), WorldConfig(), config.evaluation)
               for name, spec in chosen.items()}
    directory = Path(config.results_dir) / "functional"
    directory.mkdir(parents=True, exist_ok=True)
    path = plot_functional(results, directory / "functional.png", t_range=(10.0, 16.0))
    table = pd.DataFrame([{**episode_row(n, r, chosen[n].stride_duration),
                           "roll_amplitude": float(r.timeseries["roll"].std()),
                           "pitch_amplitude": float(r.timeseries["pitch"].std()),
                           "max_clearance": float(r.timeseries[["clear_l", "clear_r"]].max().max())}
                          for n, r in results.items()])
    paths = [path, *_write(directory, "functional", table, _command("functional", config), config)]
    return paths + _functional_on_a_slope(config, directory)


FEEDBACK_SLOPE = -16.0  # degrees: where hand-tuned pitch feedback walks and the short-step CPG falls


def _functional_on_a_slope(config: StudyConfig, directory: Path) -> list[Path]:
    """What the feedback does where it matters: the short-step CPG without and with pitch feedback (and the
    evolved feedback gait with the widest walkable range, once the sweep has run) on FEEDBACK_SLOPE."""
    from symgait.walking import hand_tuned_spec
    from symgait.plots import plot_functional
    from symgait.sim import WorldConfig, run_episode

    specs = {name: hand_tuned_spec(name) for name in ("cpg-short", "cpg-short-fb")}
    widest = _widest_feedback_range(config)
    if widest:
        specs[widest] = study_controllers(config, kinds=(kind_of(widest),))[widest]
    world = WorldConfig(slope_deg=FEEDBACK_SLOPE)
    results = {name: run_episode(FormulaController(spec), world, config.evaluation) for name, spec in specs.items()}
    path = plot_functional(results, directory / "functional_slope.png", t_range=(0.0, 12.0))
    rows = []
    for name, r in results.items():
        ts = r.timeseries
        stand = ts[ts["t"] < 0.5]                    # before the gait starts: the sensor reads the slope
        walk = ts[ts["t"] >= 3.0]                    # after the ramp: the gait at full amplitude
        steady = not r.fell and len(walk) > 1        # a falling torso's pitch says nothing of the gait
        rows.append({**episode_row(name, r, specs[name].stride_duration), "slope": FEEDBACK_SLOPE,
                     "standing_pitch": float(stand["pitch"].mean()) if len(stand) else None,
                     "walking_pitch": float(walk["pitch"].mean()) if steady else None,
                     "walking_pitch_std": float(walk["pitch"].std()) if steady else None})
    table = pd.DataFrame(rows)[["controller", "slope", "distance", "velocity", "fell", "fall_time", "standing_pitch",
                                "walking_pitch", "walking_pitch_std"]]
    return [path, *_write(directory, "functional_slope", table, _command("functional", config), config)]


def _best_of_flat(config: StudyConfig, kind: str, *, include_falls: bool = False) -> str | None:
    """The controller of this kind that went furthest in the flat-ground table (by default, without falling)."""
    flat = pd.read_csv(Path(config.results_dir) / "flat" / "flat.csv")
    rows = flat[(flat["controller"].map(kind_of) == kind) & (include_falls | ~flat["fell"].astype(bool))]
    return None if rows.empty else str(rows.sort_values("distance", ascending=False).iloc[0]["controller"])


def _uses_feedback(controller: str, *, references: bool) -> bool:
    from symgait.walking import HAND_TUNED, hand_tuned_spec

    if references and controller in HAND_TUNED:
        return hand_tuned_spec(controller).uses_feedback
    return kind_of(controller) is not None and KINDS[kind_of(controller)].feedback


def _widest_feedback_range(config: StudyConfig, *, references: bool = False) -> str | None:
    """The evolved (with references, also hand-tuned) feedback gait with the widest walkable range of
    slopes, if the slope sweep has been run."""
    path = Path(config.results_dir) / "slopes" / "walkable_range.csv"
    if not path.is_file():
        return None
    ranges = pd.read_csv(path).dropna(subset=["width_deg"])
    feedback = ranges[ranges["controller"].map(lambda n: _uses_feedback(n, references=references))]
    return None if feedback.empty else str(feedback.sort_values("width_deg", ascending=False,
                                                                kind="stable").iloc[0]["controller"])


def run_export(config: StudyConfig, progress=None, *, generated: Path | None = None) -> list[Path]:
    """Deliverable: the best open-loop and feedback gaits on flat ground, the evolved and the overall feedback
    gait with the widest walkable range of slopes (once the sweep has run) and the CPG, exported as Python and C into
    ``generated/``, each module loaded back and simulated again: its figures must equal the formula's."""
    from symgait.export import export_gait, load_controller
    from symgait.paths import generated_dir
    from symgait.sim import WorldConfig, run_episode

    if not (Path(config.results_dir) / "flat" / "flat.csv").is_file():
        run_flat(config, progress)
    chosen = ["baseline"] + [n for n in (_best_of_flat(config, k) for k in ("open", "feedback")) if n]
    widest = _widest_feedback_range(config)
    for name in (widest, _widest_feedback_range(config, references=True)):
        if name and name not in chosen:
            chosen.append(name)
    specs = study_controllers(config, kinds=ALL_KINDS if widest else ("open", "feedback"), progress=progress,
                              references=True)
    generated = Path(generated) if generated is not None else generated_dir()
    rows, paths = [], []
    for name in chosen:
        spec = specs[name]
        reference = episode_row(name, run_episode(FormulaController(spec), WorldConfig(), config.evaluation),
                                spec.stride_duration)
        for lang, suffix in (("python", ".py"), ("c", ".c")):
            files = export_gait(spec, lang=lang, out_dir=generated / f"study-{name}" / lang, name="controller")
            paths += files
            module = next(p for p in files if p.suffix == suffix and p.name != "main.c")
            row = episode_row(name, run_episode(load_controller(module), WorldConfig(), config.evaluation),
                              spec.stride_duration)
            same = all(row[k] == reference[k] for k in ("distance", "velocity", "lateral_drift", "fell", "energy"))
            rows.append({"controller": name, "module": str(module.relative_to(generated.parent)),
                         "distance": row["distance"], "velocity": row["velocity"], "fell": row["fell"],
                         "formula_distance": reference["distance"], "identical_to_formula": same})
    paths += _write(Path(config.results_dir) / "export", "export_check", pd.DataFrame(rows),
                    _command("export", config), config)
    return paths


def run_rates(config: StudyConfig, progress=None) -> list[Path]:
    from symgait.study._claims import run_rates as rates

    return rates(config, progress, episodes=config.rate_episodes, write=_write)


EXPERIMENTS = {
    "flat": run_flat,
    "slopes": run_slopes,
    "slope-evolve": run_slope_evolution,
    "course": run_course,
    "functional": run_functional,
    "export": run_export,
    "rates": run_rates,   # last: it re-measures the controllers the others evolve
}

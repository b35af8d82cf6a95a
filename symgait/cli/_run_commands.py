"""Commands on runs: evolve, table, export and study."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click

from symgait.runs import TRAINING_SEED

from ._options import (CLIError, _check_duration, _name_values, _rank_option, _terrain_and_pushes, _terrain_options,
                       _writable)

# ----------------------------------------------------------------------------- evolve
@click.command()
@click.option("--preset", default="quick", show_default=True, help="quick, flat, slope or course.")
@click.option("--population", type=int, default=None, help="Individuals per generation (>= 2).")
@click.option("--generations", type=click.IntRange(min=1), default=None,
              help="Generations in all (>= 1); with --resume, the run's new total.")
@click.option("--budget", type=float, default=None, metavar="EPISODES",
              help="Stop once this many episodes (of --duration) are spent; alone, the budget ends the run. "
                   "With --resume, raises the run's budget.")
@click.option("--screen", type=float, default=None, metavar="SECONDS",
              help="Screen every genome with one episode this long on one condition; only one that stays up "
                   "is evaluated in full.")
@click.option("--tune", is_flag=True, help="Tune the constants of the best structures by CMA-ES (memetic GP).")
@click.option("--heading-horizon", type=float, default=None, metavar="SECONDS",
              help="Judge the walking gate's heading over this many seconds: a training episode shorter than "
                   "it may turn its share of the criterion's 20 deg (30: 8 deg in 12 s); 0: 20 deg over any "
                   "episode; default: the preset's (30 in quick, 0 in the others).")
@click.option("--restart-after", type=int, default=None, metavar="G",
              help="Start the search again from fresh random trees when its best has not risen by 5 cm for G "
                   "generations (the hall of fame stays); default: never.")
@click.option("--episodes", type=int, default=None,
              help="Randomised episodes per condition (default: the preset's, 3 for quick, 1 for the others); their worlds are drawn from --seed.")
@click.option("--early-stop/--no-early-stop", default=None,
              help="End hopeless episodes early (no forward progress after 4 s, or 1 m sideways), "
                   "scored as a fall (default: on).")
@click.option("--skip-after-fall/--all-worlds", default=None,
              help="With --episodes K > 1, run no more of a condition's worlds after a fall there, each scored "
                   "as the fall (default: on in the quick preset without --feedback, off otherwise).")
@click.option("--seed", type=int, default=TRAINING_SEED, show_default=True,
              help="Seed of the run: its random trees and the worlds it trains on.")
@click.option("--feedback/--no-feedback", default=None, help="Allow sensory leaves (default: the preset's).")
@click.option("--slope", type=float, multiple=True, metavar="DEG",
              help="Evolve on this slope (degrees) instead of the preset's ground; repeated, on each "
                   "slope given (one condition each, scored by --aggregate).")
@click.option("--stride-duration", type=float, default=None, help="Fixed stride duration T (s).")
@click.option("--duration", type=float, default=None, help="Simulated seconds per episode.")
@click.option("--fall-penalty", type=float, default=None, help="Metres a fall costs (default 1).")
@click.option("--early-fall-penalty", type=float, default=None,
              help="Metres more for a fall at the start, scaled by the fraction of the episode lost "
                   "(default: 2 in the quick preset without --feedback, 0 otherwise).")
@click.option("--jump-weight", type=float, default=None,
              help="Metres a gait loses per unit share of control ticks in which a joint target jumps by "
                   "more than 0.1 rad (default 5; 0 lets commands chatter).")
@click.option("--aggregate", default=None,
              help="How the conditions' scores make the fitness: mean (the default) or min (the worst slope).")
@click.option("--seed-baseline", is_flag=True, help="Put the hand-tuned CPG into the initial population.")
@click.option("--seed-gait", default=None,
              help="Put this hand-tuned gait into the initial population: baseline, cpg-short or cpg-short-fb.")
@click.option("--from-run", type=click.Path(path_type=Path), default=None, metavar="RUN",
              help="Start from a finished run's hall of fame and last population (e.g. a --feedback stage "
                   "after an open-loop run) instead of random trees.")
@click.option("--scaled-inputs", is_flag=True,
              help="Sensory leaves read each input divided by its typical magnitude, not in physical units.")
@click.option("--grammar", type=click.Choice(["stride", "motion", "none"]), default=None,
              help="The formulas' grammar (default stride: the phase only as sin/cos/bell(phi + c), the stride's "
                   "frequency); motion (harmonics up to 3) or none (untyped) as older runs, e.g. for --from-run of one.")
@click.option("--variation", multiple=True, metavar="NAME=WEIGHT",
              help="Weight of a variation operator, e.g. insertion=0.1 (repeatable).")
@click.option("--workers", type=int, default=None, help="Worker processes (default: one per core; 0: in-process).")
@click.option("--scheduler", default=None, help="Evaluate on an existing Dask cluster at tcp://HOST:PORT.")
@click.option("--dask-local", type=int, default=None, help="Start a local Dask cluster of N workers.")
@click.option("--run-dir", type=click.Path(path_type=Path), default=None,
              help="Run directory (default: runs/<preset>-seed<S>-<time>).")
@click.option("--resume", is_flag=True,
              help="Continue the run in --run-dir (or the latest run) from its checkpoint, with its saved settings; "
                   "--generations or --budget set its new limits (at least what it has done).")
@click.option("--quiet", is_flag=True, help="Log lines instead of a live progress bar.")
@_terrain_options
def evolve(preset, population, generations, budget, screen, tune, heading_horizon, restart_after, episodes, early_stop, skip_after_fall, seed, feedback, slope, stride_duration, duration, fall_penalty,
           early_fall_penalty, jump_weight, aggregate, seed_baseline, seed_gait, from_run, scaled_inputs, grammar, variation, workers,
           scheduler, dask_local, run_dir, resume, quiet, slope_range, pushes, push_directions, push_duration, vary):
    """Evolve a walking gait; checkpoints, results table and plots go into the run directory."""
    from symgait.evaluation import EvaluatorError, check_scheduler_address
    from symgait.evolution import (EvaluatorOptions, SettingsError, resume_run, settings_from_preset,
                                   settings_from_run, start_run)
    from symgait.progress import BarProgress, LogProgress
    from symgait.runs import RUNS_ROOT, RunError, latest_run

    if workers is not None and workers < 0:
        raise CLIError(f"--workers must be >= 0 (0 evaluates in this process), got {workers}")
    if duration is not None and not resume:  # with --resume it is refused below as a changed setting
        _check_duration(duration)
    if stride_duration is not None and not (0 < stride_duration < math.inf):
        raise CLIError(f"--stride-duration must be a positive number of seconds, got {stride_duration}")
    if scheduler is not None:
        try:
            check_scheduler_address(scheduler)
        except EvaluatorError as exc:
            raise CLIError(str(exc)) from None
    worlds = _terrain_and_pushes(slope_range, pushes, push_directions, push_duration, vary)
    options = EvaluatorOptions(workers=workers, scheduler=scheduler, dask_local=dask_local)
    progress = LogProgress() if quiet or not sys.stderr.isatty() else BarProgress()
    try:
        if resume:
            # --generations and --budget may extend the run; every other setting is the saved one
            given = {"--population": population, "--slope": slope or None, "--screen": screen, "--tune": tune or None,
                     "--restart-after": restart_after, "--heading-horizon": heading_horizon,
                     "--episodes": episodes,
                     "--early-stop/--no-early-stop": early_stop,
                     "--skip-after-fall/--all-worlds": skip_after_fall, "--stride-duration": stride_duration, "--duration": duration,
                     "--fall-penalty": fall_penalty, "--early-fall-penalty": early_fall_penalty,
                     "--jump-weight": jump_weight, "--seed-gait": seed_gait, "--aggregate": aggregate,
                     "--scaled-inputs": scaled_inputs or None, "--variation": variation or None,
                     "--grammar": grammar, "--from-run": from_run, "--slopes": slope_range, "--pushes": pushes,
                     "--push-directions": push_directions, "--push-duration": push_duration, "--vary": vary or None}
            clash = [k for k, v in given.items() if v is not None]
            if clash:
                raise CLIError(f"--resume continues a run with its saved settings; drop {', '.join(clash)}")
            target = run_dir if run_dir is not None else latest_run()
            _writable(target, "--run-dir")
            state = resume_run(target, options=options, progress=progress, generations=generations,
                               budget=budget)
        else:
            variation_weights = _name_values(variation, option="--variation", form="NAME=WEIGHT",
                                             example="insertion=0.1")
            settings = settings_from_preset(preset, population=population, generations=generations, seed=seed,
                                            feedback=feedback, slopes=tuple(slope) or None, stride_duration=stride_duration,
                                            duration=duration, seed_with_baseline=seed_baseline,
                                            fall_penalty=fall_penalty, early_fall_penalty=early_fall_penalty,
                                            jump_weight=jump_weight, seed_gait=seed_gait, aggregate=aggregate,
                                            scaled_inputs=scaled_inputs, variation=variation_weights,
                                            budget=budget, screen=screen, tune=tune, episodes=episodes,
                                            early_stop=early_stop is not False, skip_after_fall=skip_after_fall,
                                            restart_after=restart_after, heading_horizon=heading_horizon, **worlds,
                                            **({} if grammar is None else {"grammar": grammar}))
            if from_run is not None:
                settings = settings_from_run(settings, from_run)
            if run_dir is None:
                import datetime as dt

                stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
                run_dir = RUNS_ROOT() / f"{preset}-seed{seed}-{stamp}"
            _writable(run_dir, "--run-dir")
            state = start_run(settings, run_dir, options=options, progress=progress)
    except (SettingsError, RunError, EvaluatorError) as exc:
        raise CLIError(str(exc)) from None
    except KeyboardInterrupt:
        click.echo("interrupted: the run directory keeps the last finished generation; "
                   "continue with 'symgait evolve --resume --run-dir DIR'", err=True)
        raise click.exceptions.Exit(130)
    from symgait.evolution import finish_run

    written = finish_run(state)
    click.echo(f"run directory: {state.run_dir}")
    for path in written:
        click.echo(f"wrote {path}")


@click.command()
@click.argument("run", required=False, type=click.Path(path_type=Path))
@click.option("--latex", "with_latex", is_flag=True, help="Also print the LaTeX of every formula.")
def table(run, with_latex):
    """Print the results table of RUN (default: the latest run)."""
    from symgait.evolution import TABLE_COLUMNS, load_run, markdown_table, results_table
    from symgait.runs import CHECKPOINT_FILE, RESULTS_CSV, RunError, latest_run

    try:
        run_dir = run if run is not None else latest_run()
        state = load_run(run_dir)
        import pandas as pd

        csv = state.run_dir / RESULTS_CSV
        # results.csv is the table of the checkpoint it was written after; a run still evolving (or
        # extended) has a newer checkpoint, whose table is made here and not written into its directory
        fresh = csv.is_file() and csv.stat().st_mtime >= (state.run_dir / CHECKPOINT_FILE).stat().st_mtime
        data = None
        if fresh:
            try:
                data = pd.read_csv(csv)
            except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
                data = None  # a damaged table: the checkpoint's is made instead
        if data is None or "rank" not in data.columns:
            data = results_table(state)
        # a table written before a column existed (jump_fraction, 17 December 2026) shows it as "-"
        data = data.reindex(columns=list(dict.fromkeys([*TABLE_COLUMNS, *data.columns])))
    except RunError as exc:
        raise CLIError(str(exc)) from None
    from symgait.evolution._results import model_text

    click.echo(f"{state.run_dir}: {len(data)} hall-of-fame entries, fittest first. {model_text(state.settings.task)}")
    click.echo(markdown_table(data[list(TABLE_COLUMNS)]))
    dofs = state.settings.task.evolved_dofs
    for _, row in data.iterrows():
        click.echo(f"\nrank {row['rank']}:")
        for dof in dofs:
            click.echo(f"  {dof:<12} {row[dof]}")
            if with_latex:
                click.echo(f"  {'':<12} {row[dof + '_latex']}")


# ----------------------------------------------------------------------------- export
@click.command()
@click.option("--lang", type=click.Choice(["c", "python"]), required=True, help="Target language.")
@click.argument("what")
@_rank_option
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output directory (default: generated/<slug of the gait>/<lang>/).")
@click.option("--name", default=None,
              help="The controller's name: its file names and C prefix (a C identifier in lower case; "
                   "default: from the slug, e.g. baseline_cpg), so that two exports link into one program.")
def export(lang, what, rank, out_dir, name):
    """Write a standalone controller for WHAT: best, a run directory, or a genome/gait JSON file."""
    from symgait.export import ExportError, controller_name, export_gait, name_from_label, slug
    from symgait.resolve import ResolveError, resolve_gait, resolve_provenance

    try:
        spec, label = resolve_gait(what, rank=rank)
        # the headers state the run's simulation model, period, latency and validation
        provenance = resolve_provenance(what, rank=rank)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    try:
        name = controller_name(spec, name if name is not None else name_from_label(slug(label)))
    except ExportError as exc:
        raise CLIError(f"--name: {exc}") from None
    if out_dir is None:
        from symgait.paths import generated_dir

        out_dir = generated_dir() / slug(label) / lang
    _writable(out_dir, "--out directory")
    try:
        # The code prints the formulas exactly as evaluated (SymPy's canonical form): rounding them as
        # the results table does would make the exported gait a different gait.
        paths = export_gait(spec, lang=lang, out_dir=out_dir, name=name, provenance=provenance)
    except ExportError as exc:
        raise CLIError(str(exc)) from None
    for path in paths:
        click.echo(str(path))

# ----------------------------------------------------------------------------- study
@click.command()
@click.argument("experiment", type=click.Choice(["flat", "slopes", "slope-evolve", "course", "functional", "export",
                                                 "rates", "all"]))
@click.option("--seeds", type=click.IntRange(min=1), default=3, show_default=True, help="Evolution seeds per variant.")
@click.option("--slope-seeds", type=click.IntRange(min=1), default=2, show_default=True,
              help="Seeds of the evolutions on the slope task.")
@click.option("--population", type=click.IntRange(min=2), default=24, show_default=True)
@click.option("--generations", type=click.IntRange(min=1), default=12, show_default=True)
@click.option("--episode", type=float, default=10.0, show_default=True, help="Seconds per evolution episode.")
@click.option("--evaluation", type=float, default=30.0, show_default=True, help="Seconds per comparison episode.")
@click.option("--results-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Where the tables, plots and evolution runs go (default: ./results, only in a checkout, "
                   "whose results/runs/ the study reuses).")
@click.option("--workers", type=int, default=None, help="Worker processes (default: one per core).")
@click.option("--seed-baseline/--from-scratch", default=True, show_default=True,
              help="Start each evolution from a population holding the hand-tuned CPG, or from random trees.")
@click.option("--rate-episodes", type=click.IntRange(min=1), default=10, show_default=True,
              help="Randomised episodes per controller and condition (study rates).")
@click.option("--quiet", is_flag=True)
def study(experiment, seeds, slope_seeds, population, generations, episode, evaluation, results_dir, workers, seed_baseline,
          rate_episodes, quiet):
    """Reproduce one experiment of the study (evolutions are reused or resumed from results/runs/)."""
    from symgait.paths import is_checkout
    from symgait.progress import BarProgress, LogProgress
    from symgait.runs import RunError
    from symgait.study import EXPERIMENTS, StudyConfig

    for name, value in (("--episode", episode), ("--evaluation", evaluation)):
        if not (value > 0 and math.isfinite(value)):
            raise CLIError(f"{name} must be a positive number of seconds, got {value}")
    if results_dir is None:
        # Outside a checkout ./results holds none of the study's runs: every evolution would start anew.
        if not is_checkout(Path.cwd()):
            raise CLIError(f"{Path.cwd()} is not a symgait checkout, so ./results has none of the study's runs "
                           "and every evolution would start anew; run from the checkout or give --results-dir DIR")
        results_dir = Path("results")
    _writable(results_dir, "--results-dir")
    click.echo(f"results directory: {results_dir.resolve()} (evolution runs in {results_dir.resolve() / 'runs'})")
    config = StudyConfig(results_dir=results_dir, seeds=seeds, slope_seeds=slope_seeds, population=population, generations=generations,
                         episode=episode, evaluation=evaluation, workers=workers, seed_baseline=seed_baseline,
                         rate_episodes=rate_episodes)
    progress = LogProgress() if quiet or not sys.stderr.isatty() else BarProgress()
    names = list(EXPERIMENTS) if experiment == "all" else [experiment]
    try:
        for name in names:
            for path in EXPERIMENTS[name](config, progress):
                click.echo(f"wrote {path}")
    except RunError as exc:
        raise CLIError(str(exc)) from None

"""The ``symgait`` command line: a thin layer of click over the library.

Every command parses and checks its arguments, calls one library function and prints. Errors in
the user's input end with one line on stderr and exit code 2.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from symgait.paths import DataDirError, OutputDirError, check_output_dir

EXIT_USAGE = 2


class CLIError(click.ClickException):
    exit_code = EXIT_USAGE


def _echo_json(obj) -> None:
    click.echo(json.dumps(obj, default=_json_default))


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return value.item()
    return str(value)


class RankType(click.ParamType):
    """A hall-of-fame rank (1 = fittest in training) or 'validated', the rank `symgait validate` chose."""

    name = "N|validated"

    def convert(self, value, param, ctx):
        from symgait.resolve import VALIDATED

        if isinstance(value, int) or value == VALIDATED:
            return value
        try:
            rank = int(value)
        except ValueError:
            rank = 0
        if rank < 1:
            self.fail(f"{value!r} is neither a rank (an integer >= 1) nor '{VALIDATED}'", param, ctx)
        return rank


_rank_option = click.option(
    "--rank", type=RankType(), default=1, show_default=True,
    help="Hall-of-fame rank of a run's gait (1 = fittest in training), or 'validated': the rank "
         "`symgait validate` chose.")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="symgait")
def cli():
    """Evolve readable CPG walking controllers for the DARwIn-OP by genetic programming."""


# ----------------------------------------------------------------------------- simulate
@cli.command()
@click.option("--controller", "controller_name", default="baseline", show_default=True,
              help="'baseline' (the hand-tuned CPG), cpg-short, cpg-short-fb, an exported controller (.py or .c), "
                   "a gait.json, 'best' or a run directory.")
@_rank_option
@click.option("--slope", type=float, default=0.0, show_default=True, help="Ground slope in degrees (+ uphill).")
@click.option("--course", default=None, help="A named course instead of a slope.")
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Directory for the time series CSV and plot (default: runs/simulate/<controller>-<ground>/).")
@click.option("--plot", is_flag=True, help="Also write a PNG of the functional analysis.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--episodes", type=int, default=1, show_default=True,
              help="Randomised episodes (worlds drawn from --seed); more than one prints the walking rate "
                   "with its 95 % Wilson interval.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed the episodes' worlds are drawn from.")
@click.option("--nominal", is_flag=True, help="The nominal world: no randomised friction, masses, servos or posture.")
@click.option("--model", "sim_model", type=click.Choice(["mx28", "velocity-servo"]), default="mx28",
              show_default=True, help="Simulation model: the MX-28 motor, or the velocity servos of runs "
                                      "made before 15 December 2026 (ideal sensors, no latency, nominal world).")
@click.option("--world", "world_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A JSON object of world settings (symgait.sim.WorldConfig fields: friction, latency, "
                   "mx28, sensors, randomization, ...), e.g. {\"sensors\": {\"gyro_noise\": 0.02}}.")
@click.option("--fix-input", "fixed_inputs", multiple=True, metavar="INPUT=VALUE",
              help="Hold a feedback input at a constant instead of its sensor, e.g. pitch=0 (repeatable; "
                   "formulas only): what the gait does without that pathway.")
def simulate(controller_name, rank, slope, course, duration, out_dir, plot, as_json, episodes, seed, nominal,
             sim_model, world_file, fixed_inputs):
    """Run one controller in the DART simulation and print its gait metrics."""
    from symgait.resolve import ResolveError, resolve_controller
    from symgait.report import metrics_dict, metrics_table

    world = _world_config(slope=slope, course=course, nominal=nominal, sim_model=sim_model,
                          overrides=_world_overrides(world_file))
    _check_duration(duration)
    if episodes < 1:
        raise CLIError(f"--episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise CLIError(f"--seed must be a non-negative integer, got {seed}")
    fixed = _name_values(fixed_inputs, option="--fix-input", form="INPUT=VALUE", example="pitch=0")
    try:
        controller, label = resolve_controller(controller_name, rank=rank, fixed_inputs=fixed)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    if out_dir is None:
        from symgait.runs import RUNS_ROOT

        out_dir = RUNS_ROOT() / "simulate" / _slug(f"{label}-{_world_label(world)}")
    _writable(out_dir, "--out directory")  # before the episodes, not after them
    from symgait.walking import run_rate

    rate = run_rate(controller, world, duration, episodes=episodes, seed=seed, record=True)
    result = rate.results[0]
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "timeseries.csv"
    result.timeseries.to_csv(csv, index=False)
    written = [csv]
    if plot:
        from symgait.plots import plot_functional

        written.append(plot_functional({label: result}, out_dir / "functional.png"))
    extra = {"fixed_inputs": fixed} if fixed else {}
    if episodes > 1:
        _simulate_rate_output(rate, label, world, written, as_json, extra)
        return
    if as_json:
        _echo_json({**metrics_dict(result), **extra})
    else:
        click.echo(metrics_table(result, title=f"{label} on {_world_label(world)}"))
        for path in written:
            click.echo(f"wrote {path}")


def _simulate_rate_output(rate, label, world, written, as_json, extra) -> None:
    from symgait.report import metrics_dict

    summary = rate.summary()
    per_episode = [metrics_dict(r) for r in rate.results]
    if as_json:
        _echo_json({**summary, "model": world.model_version, **extra, "per_episode": per_episode})
        return
    lo, hi = summary["success_interval"]
    click.echo(f"{label} on {_world_label(world)} ({world.model_version}), {rate.n} randomised episodes:")
    for m in per_episode:
        fall = (f"fell at {m['fall_time']:.2f} s" if m["fell"] else
                f"no fall, but not counted: {m['invalid']}" if m["invalid"] else "no fall")
        click.echo(f"  seed {int(m['seed']):>10}  distance {m['distance']:+.3f} m  velocity {m['velocity']:+.4f} m/s  {fall}")
    click.echo(f"walked {rate.successes}/{rate.n}: success rate {rate.rate:.2f} (95 % interval {lo:.2f}-{hi:.2f}); "
               f"{'walks' if rate.walks else 'does not walk'} ({summary['criterion']})")
    for path in written:
        click.echo(f"wrote {path} (episode 1)")


def _world_overrides(path: Path | None) -> dict:
    """The --world file's settings (checked by WorldConfig when the world is made)."""
    if path is None:
        return {}
    from symgait.runs import RunError, read_json

    try:
        data = read_json(path, what="world settings file")
    except RunError as exc:
        raise CLIError(str(exc)) from None
    if not isinstance(data, dict):
        raise CLIError(f"{path}: world settings must be a JSON object of WorldConfig fields")
    return data


def _world_config(*, slope: float, course: str | None, nominal: bool = False, sim_model: str = "mx28",
                  overrides: dict | None = None):
    if not math.isfinite(slope) or abs(slope) > 30:
        raise CLIError(f"--slope must be within +/-30 degrees, got {slope}")
    from symgait.sim import COURSES, WorldConfig

    if course is not None and course not in COURSES:
        raise CLIError(f"unknown course {course!r}; choose from {', '.join(sorted(COURSES))}")
    if course is not None and slope != 0.0:
        raise CLIError("give either --slope or --course, not both")
    base = WorldConfig.legacy() if sim_model == "velocity-servo" else WorldConfig()
    data = {**base.to_dict(), **(overrides or {}), "slope_deg": slope, "course": course}
    if nominal:
        data["randomization"] = None
    try:
        return WorldConfig.from_dict(data)
    except ValueError as exc:
        raise CLIError(f"--world: {exc}" if overrides else str(exc)) from None


def _slug(text: str) -> str:
    from symgait.export import slug

    return slug(text)


def _check_duration(duration: float) -> None:
    from symgait.sim import MAX_DURATION

    if not (0 < duration <= MAX_DURATION):  # also refuses NaN
        raise CLIError(f"--duration must be a number of seconds within 0 < duration <= {MAX_DURATION:g}, "
                       f"got {duration}")


def _writable(path: Path, what: str) -> Path:
    """Fail now, with one line, if ``path`` cannot become a directory we write to (nothing is created)."""
    try:
        return check_output_dir(path, what=what)
    except OutputDirError as exc:
        raise CLIError(str(exc)) from None


def _world_label(world) -> str:
    if world.course:
        return f"course {world.course}"
    return "flat ground" if world.slope_deg == 0 else f"a {world.slope_deg:+g} degree slope"


# ----------------------------------------------------------------------------- ablate
@cli.command()
@click.argument("controller_name", metavar="CONTROLLER", default="best")
@_rank_option
@click.option("--slope", type=float, default=0.0, show_default=True, help="Ground slope in degrees (+ uphill).")
@click.option("--course", default=None, help="A named course instead of a slope.")
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds per episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=10, show_default=True,
              help="Randomised episodes per row, the same worlds for every row.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed the episodes' worlds are drawn from.")
@click.option("--fix-input", "fixed_inputs", multiple=True, metavar="INPUT=VALUE",
              help="Hold this input at VALUE instead of its mean over the first world (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
def ablate(controller_name, rank, slope, course, duration, episodes, seed, fixed_inputs, as_json):
    """Which sensors a gait needs: it walks again with each feedback input held at its mean, then all.

    CONTROLLER is a gait with feedback: a run directory, 'best', a gait or genome .json, or cpg-short-fb."""
    from symgait.resolve import ResolveError, resolve_gait
    from symgait.walking import WITH_SENSORS, ablate as run_ablation

    world = _world_config(slope=slope, course=course)
    _check_duration(duration)
    values = _name_values(fixed_inputs, option="--fix-input", form="INPUT=VALUE", example="pitch=0")
    try:
        spec, label = resolve_gait(controller_name, rank=rank)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    try:
        result = run_ablation(spec, world, duration, episodes=episodes, seed=seed, values=values)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    again = (f"symgait simulate --controller {controller_name}" + (f" --rank {rank}" if rank != 1 else "")
             + f" --episodes {episodes} "
             f"--duration {duration:g} --seed {seed}" + (f" --slope {slope:g}" if slope else "")
             + (f" --course {course}" if course else ""))
    if as_json:
        _echo_json({"controller": label, "model": world.model_version, "world": _world_label(world),
                    "duration": duration, "seed": seed, "held": result.held, "needs_sensors": result.needs_sensors,
                    "rows": result.rows(), "simulate": again})
        return
    click.echo(f"{label} on {_world_label(world)} ({world.model_version}), {episodes} randomised episodes "
               f"of {duration:g} s from seed {seed} per row:")
    click.echo(f"  {'held':<34} {'walked':>7}  {'95 % interval':>13}  {'falls':>5}  mean velocity")
    for row in result.rows():
        held = ", ".join(f"{n}={v:g}" for n, v in row["held"].items()) or row["label"]
        lo, hi = row["success_interval"]
        velocity = row["mean_velocity"]
        click.echo(f"  {held:<34} {row['walked']:>3}/{row['episodes']:<3}  {lo:>6.2f}-{hi:<6.2f}  {row['falls']:>5}  "
                   + ("-" if velocity is None else f"{velocity:.4f} m/s"))
    verdict = ("needs its sensors: it walks with them and not with every input held" if result.needs_sensors else
               "does not need its sensors" if result.rates[WITH_SENSORS].walks else
               "does not walk with its sensors, so the ablation says nothing of them")
    click.echo(f"{label} {verdict}.")
    click.echo(f"all inputs held, again: {again} {result.fix_input_options()}")


# ----------------------------------------------------------------------------- validate
@cli.command()
@click.argument("run", metavar="RUN", default="best")
@click.option("--slope", type=float, default=0.0, show_default=True, help="Ground slope in degrees (+ uphill).")
@click.option("--course", default=None, help="A named course instead of a slope.")
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds per episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=10, show_default=True,
              help="Randomised worlds per hall-of-fame entry, the same worlds for every entry.")
@click.option("--seed", type=click.IntRange(min=0), default=1000, show_default=True,
              help="Seed the validation worlds are drawn from: not the run's, nor the one held out for a claim.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
def validate(run, slope, course, duration, episodes, seed, as_json):
    """Choose a run's gait on longer validation worlds: every hall-of-fame entry, then the one that walks.

    RUN is a run directory or 'best' (the latest run). Writes RUN/validation.json; use the chosen rank
    with --rank validated (or its number) in simulate, ablate, export and replay."""
    from symgait.evolution import validate_run
    from symgait.runs import RunError

    world = _world_config(slope=slope, course=course)
    _check_duration(duration)
    if run != "best" and not Path(run).is_dir():
        raise CLIError(f"{run!r} is not a run directory; give one, or 'best' for the latest run")
    try:
        result = validate_run(None if run == "best" else Path(run), world, episodes=episodes,
                              duration=duration, seed=seed)
    except RunError as exc:
        raise CLIError(str(exc)) from None
    if as_json:
        _echo_json(result.to_dict())
        return
    click.echo(f"{result.run_dir} on {_world_label(world)} ({world.model_version}), {episodes} randomised "
               f"episodes of {duration:g} s from seed {seed} per hall-of-fame entry:")
    click.echo(f"  {'rank':>4}  {'fitness':>8}  {'walked':>7}  {'95 % interval':>13}  {'falls':>5}  "
               f"{'invalid':>7}  mean velocity")
    for row in result.rows:
        lo, hi = row["success_interval"]
        velocity = row["mean_velocity"]
        mark = "  <- chosen" if row["rank"] == result.chosen else ""
        click.echo(f"  {row['rank']:>4}  {row['fitness']:>8.4g}  {row['walked']:>3}/{row['episodes']:<3}  "
                   f"{lo:>6.2f}-{hi:<6.2f}  {row['falls']:>5}  {row['invalid']:>7}  "
                   + ("-" if velocity is None else f"{velocity:.4f} m/s") + mark)
    click.echo(f"chosen: rank {result.chosen} (written to {result.run_dir / 'validation.json'}); "
               f"e.g. symgait simulate --controller {run} --rank validated")


# ----------------------------------------------------------------------------- evolve
def _name_values(pairs, *, option: str, form: str, example: str) -> dict | None:
    """Repeated NAME=NUMBER options as a dict; the names are checked where they are used."""
    values = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = None
        if not sep or not name or value is None:
            raise CLIError(f"{option} takes {form}, e.g. {example}, got {pair!r}")
        values[name.strip()] = value
    return values or None


@cli.command()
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
@click.option("--seed", type=int, default=0, show_default=True)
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
def evolve(preset, population, generations, budget, screen, tune, restart_after, episodes, early_stop, skip_after_fall, seed, feedback, slope, stride_duration, duration, fall_penalty,
           early_fall_penalty, jump_weight, aggregate, seed_baseline, seed_gait, from_run, scaled_inputs, variation, workers,
           scheduler, dask_local, run_dir, resume, quiet):
    """Evolve a walking gait; checkpoints, results table and plots go into the run directory."""
    from symgait.evaluation import EvaluatorError, check_scheduler_address
    from symgait.evolution import (EvaluatorOptions, SettingsError, resume_run, settings_from_preset,
                                   settings_from_run, start_run)
    from symgait.progress import BarProgress, LogProgress
    from symgait.runs import RUNS_ROOT, RunError, latest_run

    if workers is not None and workers < 0:
        raise CLIError(f"--workers must be >= 0 (0 evaluates in this process), got {workers}")
    if scheduler is not None:
        try:
            check_scheduler_address(scheduler)
        except EvaluatorError as exc:
            raise CLIError(str(exc)) from None
    options = EvaluatorOptions(workers=workers, scheduler=scheduler, dask_local=dask_local)
    progress = LogProgress() if quiet or not sys.stderr.isatty() else BarProgress()
    try:
        if resume:
            # --generations and --budget may extend the run; every other setting is the saved one
            given = {"--population": population, "--slope": slope or None, "--screen": screen, "--tune": tune or None,
                     "--restart-after": restart_after,
                     "--episodes": episodes,
                     "--early-stop/--no-early-stop": early_stop,
                     "--skip-after-fall/--all-worlds": skip_after_fall, "--stride-duration": stride_duration, "--duration": duration,
                     "--fall-penalty": fall_penalty, "--early-fall-penalty": early_fall_penalty,
                     "--jump-weight": jump_weight, "--seed-gait": seed_gait, "--aggregate": aggregate,
                     "--scaled-inputs": scaled_inputs or None, "--variation": variation or None,
                     "--from-run": from_run}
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
                                            restart_after=restart_after)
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


@cli.command()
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
@cli.command()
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
    from symgait.resolve import ResolveError, resolve_gait

    try:
        spec, label = resolve_gait(what, rank=rank)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    try:
        name = controller_name(spec, name if name is not None else name_from_label(slug(label)))
    except ExportError as exc:
        raise CLIError(f"--name: {exc}") from None
    if out_dir is None:
        from symgait.paths import project_root

        out_dir = project_root() / "generated" / slug(label) / lang
    _writable(out_dir, "--out directory")
    try:
        # The code prints the formulas exactly as evaluated (SymPy's canonical form): rounding them as
        # the results table does would make the exported gait a different gait.
        paths = export_gait(spec, lang=lang, out_dir=out_dir, name=name)
    except ExportError as exc:
        raise CLIError(str(exc)) from None
    for path in paths:
        click.echo(str(path))


# ----------------------------------------------------------------------------- replay
@cli.command()
@click.argument("what")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Animation file: .gif or .html (self-contained page).")
@_rank_option
@click.option("--slope", type=float, default=0.0, show_default=True)
@click.option("--course", default=None)
@click.option("--duration", type=float, default=10.0, show_default=True)
@click.option("--fps", type=float, default=20.0, show_default=True)
def replay(what, out_file, rank, slope, course, duration, fps):
    """Animate a gait (side and front view): best, a run, an exported controller or a gait file."""
    from symgait.replay import ReplayError, replay as make_replay
    from symgait.resolve import ResolveError, resolve_controller

    world = _world_config(slope=slope, course=course)
    _check_duration(duration)
    if out_file.suffix.lower() not in (".gif", ".html"):
        raise CLIError(f"--out must end in .gif or .html, got {out_file.name!r}")
    if out_file.is_dir():
        raise CLIError(f"--out {out_file} is a directory; give a file name ending in .gif or .html")
    _writable(out_file.parent, f"--out {out_file}: its directory")
    try:
        controller, label = resolve_controller(what, rank=rank)
        path = make_replay(controller, world, duration, out_file, fps=fps, title=label)
    except (ResolveError, ReplayError) as exc:
        raise CLIError(str(exc)) from None
    click.echo(f"wrote {path}")


# ----------------------------------------------------------------------------- study
@cli.command()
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


# ----------------------------------------------------------------------------- bench
@cli.group()
def bench():
    """Speed benchmarks; each prints figures and ratios measured in one run (see each --help)."""


def _print_bench(result: dict, as_json: bool) -> None:
    if as_json:
        _echo_json(result)
        return
    width = max(len(k) for k in result)
    for key, value in result.items():
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        click.echo(f"{key:<{width}}  {text}")


@bench.command("sim")
@click.option("--steps", type=click.IntRange(min=100), default=4000, show_default=True,
              help="Physics steps per measurement.")
@click.option("--episode-duration", type=click.FloatRange(min=0.1, max=600), default=10.0, show_default=True,
              help="Seconds of the walking episode whose cost is measured at the default and the reference fidelity.")
@click.option("--json", "as_json", is_flag=True)
def bench_sim_cmd(steps, episode_duration, as_json):
    """One baseline-CPG episode of --steps physics steps: its wall time per step against world.step().

    episode_step_us is the whole episode's wall time per physics step, unrecorded as an evaluation
    runs it (servos, the sensors the controller reads, checks, controller); bare_step_us the mean
    time of world.step() alone, timed inside the same episode; ratio the first over the second;
    realtime_factor simulated over wall-clock seconds; ratio_recorded the ratio of a recorded episode
    (every sensor, the time series).
    episodes_per_core_hour (and _reference): --episode-duration episodes per CPU hour at the default
    fidelity (and at the reference one), measured alternately; fidelity_speedup their ratio.
    cost_vs_velocity_servo: this model's episode wall time per simulated second over that of the
    model before the MX-28 rewrite (its own CPG), measured alternately.
    """
    from symgait.walking import VELOCITY_SERVO_BASELINE, baseline_controller
    from symgait.sim.bench import bench_sim

    _print_bench(bench_sim(steps=steps, controller=baseline_controller(), episode_duration=episode_duration,
                           old_controller=baseline_controller(VELOCITY_SERVO_BASELINE)),
                 as_json)


@bench.command("gp")
@click.option("--run", "run_dir", type=click.Path(path_type=Path), default=None,
              help="Read this run directory's history.jsonl instead of running a new evolution.")
@click.option("--population", type=click.IntRange(min=2), default=16, show_default=True,
              help="Population of the new evolution.")
@click.option("--generations", type=click.IntRange(min=1), default=3, show_default=True,
              help="Generations of the new evolution.")
@click.option("--duration", type=click.FloatRange(min=0.5, max=600), default=3.0, show_default=True,
              help="Simulated seconds per episode of the new evolution.")
@click.option("--workers", type=click.IntRange(min=0), default=None,
              help="Evaluation processes of the new evolution (default one per core, 0 in-process).")
@click.option("--json", "as_json", is_flag=True)
def bench_gp_cmd(run_dir, population, generations, duration, workers, as_json):
    """The GP engine's share of a real gait evolution's wall time.

    Times a new short evolution on the quick preset (real DART episodes) or reads --run's
    history: overhead_share is the engine's time in ask/tell (variation, selection, cache,
    bookkeeping) over the generations' wall time, evaluation_share that of the evaluations. The
    synthetic_* keys are the engine's seconds per generation on a synthetic worst case (200
    genomes grown to the size limits by a fitness that rewards size), with no evaluations.
    """
    from symgait.evolution.bench import bench_gp
    from symgait.runs import RunError
    from symgait.serialize import FormatError

    try:
        result = bench_gp(run_dir=run_dir, population=population, generations=generations,
                          duration=duration, workers=workers)
    except (FormatError, RunError) as exc:
        raise CLIError(str(exc)) from None
    _print_bench(result, as_json)


@bench.command("controller")
@click.option("--json", "as_json", is_flag=True)
def bench_controller_cmd(as_json):
    """Microseconds per control tick of one 60-node gait in each implementation.

    lambdify_us (FormulaController), python_us (the generated module) and c_ctypes_us (the
    generated C through ctypes) time step() calls from Python; c_loop_us times the generated C in
    a C loop (clock_gettime). Needs a C compiler.
    """
    from symgait.export.bench import bench_controller

    _print_bench(bench_controller(), as_json)


@bench.command("evolve")
@click.option("--population", type=click.IntRange(min=2), default=24, show_default=True)
@click.option("--generations", type=click.IntRange(min=2), default=3, show_default=True)
@click.option("--duration", type=float, default=4.0, show_default=True, help="Simulated seconds per episode.")
@click.option("--json", "as_json", is_flag=True)
def bench_evolve_cmd(population, generations, duration, as_json):
    """The same seeded quick-preset evolution in-process and on 2 worker processes.

    overhead_share: the share of the pool run's generation wall time (generations after the
    first, which starts the workers) spent outside the evaluation map (engine, checkpoint and
    history writes); speedup_2_workers: the serial run's evaluation time over the pool run's.
    """
    from symgait.evolution.bench import bench_evolve

    _print_bench(bench_evolve(population=population, generations=generations, duration=duration), as_json)


@bench.command("search")
@click.option("--seeds", type=int, default=3, show_default=True, help="Seeds per method and start.")
@click.option("--budget", type=float, default=300.0, show_default=True, metavar="EPISODES",
              help="Episodes each run may spend (a screen episode counts its share).")
@click.option("--duration", type=float, default=10.0, show_default=True, help="Seconds per training episode.")
@click.option("--episodes", type=int, default=3, show_default=True, metavar="K",
              help="Randomised training worlds per condition, drawn from each run's seed (every method).")
@click.option("--validation", type=float, default=30.0, show_default=True, help="Seconds of a validation episode.")
@click.option("--validation-episodes", type=int, default=10, show_default=True, metavar="N",
              help="Held-out randomised worlds every gait (and the hand-tuned CPG) is validated on.")
@click.option("--validation-seed", type=int, default=1000, show_default=True,
              help="The run seed the held-out worlds are drawn from (not a training seed 0..S-1).")
@click.option("--population", type=int, default=16, show_default=True, help="GP population.")
@click.option("--screen", type=float, default=None, help="Seconds of the GP's screen episode (default a third of --duration).")
@click.option("--methods", default=",".join(("gp", "gp-plain", "cma-cpg")), show_default=True)
@click.option("--starts", default="scratch,cpg", show_default=True, help="scratch (no seed gait) and/or cpg (seeded).")
@click.option("--workers", type=int, default=None, help="Worker processes (default: one per core).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Also write search.json and README.md (the table and the command) here.")
@click.option("--json", "as_json", is_flag=True)
def bench_search_cmd(seeds, budget, duration, episodes, validation, validation_episodes, validation_seed, population,
                     screen, methods, starts, workers, out_dir, as_json):
    """GP with grammar, tuning and screen against the plain GP and CMA-ES on the CPG, at one episode budget,
    trained on K randomised worlds per run and validated on N held-out ones."""
    from symgait.evolution.bench_search import SearchBenchConfig, SearchBenchError, bench_search, search_markdown

    if workers is not None and workers < 0:
        raise CLIError(f"--workers must be >= 0 (0 evaluates in this process), got {workers}")
    try:
        config = SearchBenchConfig(seeds=seeds, budget=budget, duration=duration, episodes=episodes,
                                   validation=validation, validation_episodes=validation_episodes,
                                   validation_seed=validation_seed, population=population, screen=screen,
                                   workers=workers,
                                   methods=tuple(m.strip() for m in methods.split(",") if m.strip()),
                                   starts=tuple(m.strip() for m in starts.split(",") if m.strip()))
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    try:
        result = bench_search(config, log=None if as_json else lambda line: click.echo(line, err=True))
    except SearchBenchError as exc:  # the CPG's validation lost to the machine: nothing to compare with
        raise CLIError(str(exc)) from None
    command = (f"symgait bench search --seeds {seeds} --budget {budget:g} --duration {duration:g} "
               f"--episodes {episodes} --validation {validation:g} --validation-episodes {validation_episodes} "
               f"--validation-seed {validation_seed} --population {population}"
               + ("" if screen is None else f" --screen {screen:g}")
               + f" --methods {','.join(config.methods)} --starts {','.join(config.starts)}"
               + ("" if workers is None else f" --workers {workers}")
               + ("" if out_dir is None else f" --out {out_dir}"))
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "search.json").write_text(json.dumps(result, indent=1, default=_json_default) + "\n")
        (out_dir / "README.md").write_text("# Search methods at one episode budget\n\n" + search_markdown(result, command))
    if as_json:
        _echo_json({k: v for k, v in result.items() if k != "runs"} | {"runs": [
            {k: v for k, v in r.items() if k != "trace"} for r in result["runs"]]})
    else:
        click.echo(search_markdown(result, command))


def main(argv=None) -> int:
    """Entry point: click in non-standalone mode so that usage errors stay one line."""
    try:
        cli.main(args=argv, prog_name="symgait", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("symgait: aborted", err=True)
        return 130
    except click.UsageError as exc:
        click.echo(f"symgait: error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except click.ClickException as exc:
        click.echo(f"symgait: error: {exc.format_message()}", err=True)
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except DataDirError as exc:
        click.echo(f"symgait: error: {exc}", err=True)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":
    sys.exit(main())

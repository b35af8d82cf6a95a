"""Commands on one gait: simulate, ablate, validate (the choice of a run's gait) and replay."""

from __future__ import annotations

import math
from pathlib import Path

import click

from symgait.sim.versions import MODEL_CHOICES

from symgait.runs import EVALUATION_SEED, VALIDATION_SEED

from ._options import (CLIError, _check_duration, _drawn_world, _echo_json, _ground_options, _name_values,
                       _param_option, _rank_option, _robotis_params, _slug, _terrain_and_pushes, _terrain_options,
                       _world_config, _world_label, _world_overrides, _writable)

# ----------------------------------------------------------------------------- simulate
@click.command()
@click.option("--controller", "controller_name", default="baseline", show_default=True,
              help="'baseline' (the hand-tuned CPG), cpg-short, cpg-short-fb, 'robotis' (the ROBOTIS walking "
                   "module), an exported controller (.py or .c), a gait.json, 'best' or a run directory.")
@_rank_option
@_ground_options
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Directory for the time series CSV and plot (default: runs/simulate/<controller>-<ground>/).")
@click.option("--plot", is_flag=True, help="Also write a PNG of the functional analysis (and, for a gait with "
              "sensory leaves, reflex.png and reflex.csv: what its sensors added to the targets).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--episodes", type=int, default=1, show_default=True,
              help="Randomised episodes (worlds drawn from --seed); more than one prints the walking rate "
                   "with its 95 % Wilson interval.")
@click.option("--seed", type=int, default=EVALUATION_SEED, show_default=True,
              help="Seed the episodes' worlds are drawn from: by default neither a default run's training seed "
                   "nor validate's; a run's own seed is refused.")
@click.option("--nominal", is_flag=True, help="The nominal world: no randomised friction, masses, servos or posture.")
@click.option("--model", "sim_model", type=click.Choice(list(MODEL_CHOICES)), default="mx28",
              show_default=True, help="Simulation model: the MX-28 motor with its gears' load friction "
                                      "and the CAD torso's centre of mass (mx28-motor/4); mx28-v3, with "
                                      "Webots' torso centre of mass (mx28-motor/3, runs of 21 to 24 December "
                                      "2026); mx28-v2, without the gears' load friction (mx28-motor/2, runs of 21 December "
                                      "2026); mx28-v1, the motor model of runs made from 15 to 21 December 2026 "
                                      "(mx28-motor/1); or the velocity servos of runs made before (ideal sensors, "
                                      "no latency, nominal world).")
@click.option("--world", "world_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A JSON object of world settings (symgait.sim.WorldConfig fields: friction, latency, "
                   "mx28, sensors, randomization, ...), e.g. {\"sensors\": {\"gyro_noise\": 0.02}}.")
@click.option("--fix-input", "fixed_inputs", multiple=True, metavar="INPUT=VALUE",
              help="Hold a feedback input at a constant instead of its sensor, e.g. pitch=0 (repeatable; "
                   "formulas only): what the gait does without that pathway.")
@_param_option
@_terrain_options
def simulate(controller_name, rank, slope, course, duration, out_dir, plot, as_json, episodes, seed, nominal,
             sim_model, world_file, fixed_inputs, params, slope_range, pushes, push_directions, push_duration, vary):
    """Run one controller in the DART simulation and print its gait metrics."""
    from symgait.resolve import ResolveError, resolve_controller
    from symgait.report import metrics_dict, metrics_table

    worlds = _terrain_and_pushes(slope_range, pushes, push_directions, push_duration, vary)
    world = _world_config(slope=slope, course=course, nominal=nominal, sim_model=sim_model,
                          overrides=_world_overrides(world_file))
    _check_duration(duration)
    world = _drawn_world(world, duration, worlds, slope=slope, course=course)
    if episodes < 1:
        raise CLIError(f"--episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise CLIError(f"--seed must be a non-negative integer, got {seed}")
    fixed = _name_values(fixed_inputs, option="--fix-input", form="INPUT=VALUE", example="pitch=0")
    values = _robotis_params(params)
    try:
        controller, label = resolve_controller(controller_name, rank=rank, fixed_inputs=fixed, params=values)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    if world.randomization is not None and (controller_name == "best" or Path(controller_name).is_dir()):
        _refuse_training_seed(controller_name, seed)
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
        spec = getattr(controller, "spec", None)
        if getattr(spec, "uses_feedback", False):  # a formula with sensory leaves: what they did
            from symgait.plots import plot_reflex
            from symgait.walking import reflex_terms

            reflex = reflex_terms(spec, result.timeseries)
            reflex.to_csv(out_dir / "reflex.csv", index=False)
            marks = _course_marks(world.course, result.timeseries)
            written += [out_dir / "reflex.csv",
                        plot_reflex(result.timeseries, reflex, out_dir / "reflex.png", label=label, marks=marks)]
    extra = {"fixed_inputs": fixed} if fixed else {}
    if values:
        extra["params"] = values
    if episodes > 1:
        _simulate_rate_output(rate, label, world, written, as_json, extra)
        return
    verdict = rate.verdicts[0]
    if as_json:
        _echo_json({**metrics_dict(result), **verdict.to_dict(), "criterion": rate.criterion_dict(),
                    "model": world.model_version, **extra})
    else:
        click.echo(metrics_table(result, title=f"{label} on {_world_label(world)} ({world.model_version})",
                                 verdict=verdict))
        for path in written:
            click.echo(f"wrote {path}")

def _course_marks(course: str | None, timeseries) -> dict[str, float]:
    """When the CoM first passed each segment start of a course (label: its slope), for the plots."""
    if course is None:
        return {}
    from symgait.sim import COURSES

    marks = {}
    com_x, t = timeseries["com_x"].to_numpy(), timeseries["t"].to_numpy()
    for x, slope in COURSES[course].segment_starts():
        reached = (com_x >= x).nonzero()[0]
        if reached.size:
            marks[f"{slope:+g} deg from {x:g} m"] = float(t[reached[0]])
    return marks


def _refuse_training_seed(run: str, seed: int) -> None:
    """The worlds a run trained on say nothing of how it walks elsewhere: refuse its own seed, as validate does."""
    from symgait.evolution import load_run, refuse_training_seed
    from symgait.runs import RunError, latest_run

    try:
        refuse_training_seed(load_run(latest_run() if run == "best" else Path(run)), seed, use="simulate on",
                             other=EVALUATION_SEED)
    except RunError as exc:
        raise CLIError(str(exc)) from None


def _drawn(result) -> dict:
    """The slope and push an episode's world drew, when it drew them."""
    return {k: getattr(result, k) for k in ("slope_deg", "push") if getattr(result, k) is not None}


def _simulate_rate_output(rate, label, world, written, as_json, extra) -> None:
    from symgait.report import metrics_dict

    summary = rate.summary()
    per_episode = [{**metrics_dict(r), **_drawn(r), **v.to_dict()} for r, v in zip(rate.results, rate.verdicts)]
    if as_json:
        _echo_json({**summary, "model": world.model_version, **extra, "per_episode": per_episode})
        return
    lo, hi = summary["success_interval"]
    click.echo(f"{label} on {_world_label(world)} ({world.model_version}), {rate.n} randomised episodes:")
    for m in per_episode:
        fall = (f"fell at {m['fall_time']:.2f} s" if m["fell"] else
                f"no fall, but not counted: {m['invalid']}" if m["invalid"] else "no fall")
        verdict = "walks" if m["walks"] else f"does not walk: {m['why_not']}"
        drawn = "" if m.get("slope_deg") is None else f"slope {m['slope_deg']:+.2f} deg  "
        if m.get("push") is not None:
            t, fx, fy = m["push"]
            angle = math.degrees(math.atan2(fy, fx))
            towards = {0.0: "front", 90.0: "left", 180.0: "back", -90.0: "right"}.get(angle, f"{angle:+.0f} deg")
            drawn += f"push {math.hypot(fx, fy):g} N at {t:.2f} s to the {towards}  "
        click.echo(f"  seed {int(m['seed']):>10}  {drawn}distance {m['distance']:+.3f} m  velocity {m['velocity']:+.4f} m/s  "
                   f"{fall}; {verdict}")
    skipped = "".join(f" (skipped {s})" for s in rate.verdicts[0].skipped)
    click.echo(f"walked {rate.successes}/{rate.n}: success rate {rate.rate:.2f} (95 % interval {lo:.2f}-{hi:.2f}); "
               f"{'walks' if rate.walks else 'does not walk'} ({summary['criterion']['text']}){skipped}")
    for path in written:
        click.echo(f"wrote {path} (episode 1)")


# ----------------------------------------------------------------------------- ablate
@click.command()
@click.argument("controller_name", metavar="CONTROLLER", default="best")
@_rank_option
@_ground_options
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds per episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=10, show_default=True,
              help="Randomised episodes per row, the same worlds for every row.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed the episodes' worlds are drawn from.")
@click.option("--fix-input", "fixed_inputs", multiple=True, metavar="INPUT=VALUE",
              help="Hold this input at VALUE instead of its mean over the first world (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@_param_option
def ablate(controller_name, rank, slope, course, duration, episodes, seed, fixed_inputs, as_json, params):
    """Which sensors a gait needs: it walks again with each feedback input held at its mean, then all.

    CONTROLLER is a gait with feedback: a run directory, 'best', a gait or genome .json, or cpg-short-fb;
    or 'robotis', the ROBOTIS walking module, with and without its gyro balance."""
    from symgait.resolve import ResolveError, resolve_gait
    from symgait.walking import ROBOTIS, WITH_SENSORS, ablate as run_ablation

    world = _world_config(slope=slope, course=course)
    _check_duration(duration)
    values = _name_values(fixed_inputs, option="--fix-input", form="INPUT=VALUE", example="pitch=0")
    settings = _robotis_params(params)
    if controller_name == ROBOTIS or settings:
        if values or rank != 1 or controller_name != ROBOTIS:
            raise CLIError(f"--param applies to {ROBOTIS!r} only, whose ablation is its balance on and off "
                           "(no --fix-input, no --rank)" if controller_name != ROBOTIS else
                           f"{ROBOTIS!r} is ablated by its balance on and off: no --fix-input, no --rank")
        _ablate_robotis(settings, world, duration, episodes, seed, slope, course, as_json)
        return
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
    criterion = result.rates[WITH_SENSORS].criterion_dict()
    if as_json:
        _echo_json({"controller": label, "model": world.model_version, "world": _world_label(world),
                    "criterion": criterion,
                    "duration": duration, "seed": seed, "held": result.held, "needs_sensors": result.needs_sensors,
                    "rows": result.rows(), "simulate": again})
        return
    click.echo(f"{label} on {_world_label(world)} ({world.model_version}), {episodes} randomised episodes "
               f"of {duration:g} s from seed {seed} per row:")
    click.echo(f"  {'held':<34} {'walked':>7}  {'95 % interval':>13}  {'falls':>5}  mean velocity  first failed checks")
    for row in result.rows():
        held = ", ".join(f"{n}={v:g}" for n, v in row["held"].items()) or row["label"]
        lo, hi = row["success_interval"]
        velocity = row["mean_velocity"]
        click.echo(f"  {held:<34} {row['walked']:>3}/{row['episodes']:<3}  {lo:>6.2f}-{hi:<6.2f}  {row['falls']:>5}  "
                   + ("-" if velocity is None else f"{velocity:.4f} m/s") + "  " + _checks(row["failed_checks"]))
    verdict = ("needs its sensors: it walks with them and not with every input held" if result.needs_sensors else
               "does not need its sensors" if result.rates[WITH_SENSORS].walks else
               "does not walk with its sensors, so the ablation says nothing of them")
    click.echo(f"{label} {verdict}.")
    click.echo(f"walking criterion: {criterion['text']}")
    click.echo(f"all inputs held, again: {again} {result.fix_input_options()}")


def _ablate_robotis(values, world, duration, episodes, seed, slope, course, as_json) -> None:
    from symgait.resolve import ResolveError, robotis_params
    from symgait.walking import balance_ablation

    try:
        settings = robotis_params(values)
    except ResolveError as exc:
        raise CLIError(str(exc)) from None
    rates = balance_ablation(settings, world, duration, episodes=episodes, seed=seed)
    options = "".join(f" --param {k}={v:g}" for k, v in (values or {}).items() if k != "balance_enable")
    ground = (f" --slope {slope:g}" if slope else "") + (f" --course {course}" if course else "")
    rows = []
    for label, rate in rates.items():
        rows.append({"label": label, **rate.row(),
                     "simulate": f"symgait simulate --controller robotis{options} --param {label} "
                                 f"--episodes {episodes} --duration {duration:g} --seed {seed}{ground}"})
    on, off = rates.values()
    needs = on.walks and not off.walks
    if as_json:
        _echo_json({"controller": "robotis", "model": world.model_version, "world": _world_label(world),
                    "duration": duration, "seed": seed, "params": values or {}, "needs_sensors": needs,
                    "rows": rows})
        return
    click.echo(f"robotis on {_world_label(world)} ({world.model_version}), {episodes} randomised episodes "
               f"of {duration:g} s from seed {seed} per row:")
    click.echo(f"  {'gyro balance':<20} {'walked':>7}  {'95 % interval':>13}  {'falls':>5}  mean velocity")
    for row in rows:
        lo, hi = row["success_interval"]
        velocity = row["mean_velocity"]
        click.echo(f"  {row['label']:<20} {row['walked']:>3}/{row['episodes']:<3}  {lo:>6.2f}-{hi:<6.2f}  "
                   f"{row['falls']:>5}  " + ("-" if velocity is None else f"{velocity:.4f} m/s"))
    click.echo("robotis " + ("needs its gyro balance: it walks with it and not without." if needs else
                             "does not need its gyro balance." if on.walks else
                             "does not walk with its gyro balance, so the ablation says nothing of it."))


# ----------------------------------------------------------------------------- validate
@click.command()
@click.argument("run", metavar="RUN", default="best")
@_ground_options
@click.option("--duration", type=float, default=30.0, show_default=True, help="Simulated seconds per episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=10, show_default=True,
              help="Randomised worlds per hall-of-fame entry, the same worlds for every entry.")
@click.option("--seed", type=click.IntRange(min=0), default=VALIDATION_SEED, show_default=True,
              help="Seed the validation worlds are drawn from: not the run's, nor the one held out for a claim.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@_terrain_options
def validate(run, slope, course, duration, episodes, seed, as_json, slope_range, pushes, push_directions,
             push_duration, vary):
    """Choose a run's gait on longer validation worlds: every hall-of-fame entry, then the one that walks.

    RUN is a run directory or 'best' (the latest run). Writes RUN/validation.json; use the chosen rank
    with --rank validated (or its number) in simulate, ablate, export and replay."""
    from symgait.evolution import validate_run
    from symgait.runs import RunError

    worlds = _terrain_and_pushes(slope_range, pushes, push_directions, push_duration, vary)
    world = _world_config(slope=slope, course=course)
    _check_duration(duration)
    world = _drawn_world(world, duration, worlds, slope=slope, course=course)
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
               f"{'invalid':>7}  {'clearance':>9}  {'duty':>5}  mean velocity  first failed checks")
    for row in result.rows:
        lo, hi = row["success_interval"]
        velocity = row["mean_velocity"]
        mark = "  <- chosen" if row["rank"] == result.chosen else ""
        click.echo(f"  {row['rank']:>4}  {row['fitness']:>8.4g}  {row['walked']:>3}/{row['episodes']:<3}  "
                   f"{lo:>6.2f}-{hi:<6.2f}  {row['falls']:>5}  {row['invalid']:>7}  "
                   f"{_figure(row['median_swing_clearance'], '.4f'):>9}  {_figure(row['median_duty_factor'], '.2f'):>5}  "
                   + ("-" if velocity is None else f"{velocity:.4f} m/s") + "  " + _checks(row['failed_checks']) + mark)
    click.echo(f"walking criterion: {result.criterion['text']}")
    click.echo(f"chosen: rank {result.chosen} (written to {result.run_dir / 'validation.json'}); "
               f"e.g. symgait simulate --controller {run} --rank validated")

def _figure(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def _checks(failed: dict) -> str:
    """Check -> episodes that failed it first, as 'steps 7, velocity 1' ('-' when none failed)."""
    return ", ".join(f"{check} {n}" for check, n in failed.items()) or "-"


# ----------------------------------------------------------------------------- replay
@click.command()
@click.argument("what")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Animation file: .gif or .html (self-contained page).")
@_rank_option
@_ground_options
@click.option("--duration", type=float, default=10.0, show_default=True)
@click.option("--fps", type=float, default=20.0, show_default=True)
@_param_option
def replay(what, out_file, rank, slope, course, duration, fps, params):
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
        controller, label = resolve_controller(what, rank=rank, params=_robotis_params(params))
        path = make_replay(controller, world, duration, out_file, fps=fps, title=label)
    except (ResolveError, ReplayError) as exc:
        raise CLIError(str(exc)) from None
    click.echo(f"wrote {path}")

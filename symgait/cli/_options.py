"""What the commands share: the one-line error, JSON output, the --rank option and the world options' checks."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from symgait.paths import OutputDirError, check_output_dir
from symgait.sim import PUSH_DIRECTIONS
from symgait.sim.versions import MODEL_CHOICES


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


def _ground_options(command):
    """--slope and --course, the ground of every command that runs a gait."""
    command = click.option("--course", default=None, help="A named course instead of a slope.")(command)
    return click.option("--slope", type=float, default=0.0, show_default=True,
                        help="Ground slope in degrees (+ uphill).")(command)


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
    base = WorldConfig.for_model(MODEL_CHOICES[sim_model])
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
    drawn = world.randomization
    parts = [] if drawn is None else drawn.drawn_terrain()
    if drawn is not None and drawn.slope_range is not None:  # the drawn slopes are the ground
        return ", ".join(parts)
    if world.course:
        ground = f"course {world.course}"
    else:
        ground = "flat ground" if world.slope_deg == 0 else f"a {world.slope_deg:+g} degree slope"
    return ", ".join([ground, *parts])


_param_option = click.option(
    "--param", "params", multiple=True, metavar="NAME=VALUE",
    help="A parameter of the robotis controller (the ROBOTIS walking module's [Walking Config] names and "
         "x_move, y_move, a_move, balance_enable ...), e.g. x_move=20 (repeatable; robotis only).")


def _robotis_params(pairs) -> dict | None:
    """--param NAME=VALUE options as a dict (the names are checked by the controller)."""
    return _name_values(pairs, option="--param", form="NAME=VALUE", example="x_move=20")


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


def _terrain_options(command):
    """--slopes, --pushes, --push-directions, --push-duration and --vary: the drawn worlds of a task or a rate."""
    for option in reversed((
            click.option("--slopes", "slope_range", default=None, metavar="LOW:HIGH",
                         help="Draw each episode's ground slope uniformly in [LOW, HIGH] degrees from its seed, "
                              "e.g. -10:10."),
            click.option("--pushes", default=None, metavar="FORCE[,FORCE...]",
                         help="Push every episode once, at an instant drawn within it after 2 s, by one of these "
                              "forces (drawn per episode), e.g. 10N or 5N,10N."),
            click.option("--push-directions", type=click.Choice(list(PUSH_DIRECTIONS)), default=None,
                         help="A push's direction: a uniform angle (the default), one of front, back, left, right "
                              "drawn per episode (axes), or always from one side (from-front pushes backwards; "
                              "the same worlds as the other sides')."),
            click.option("--push-duration", type=float, default=None, metavar="SECONDS",
                         help="How long a push lasts (default 0.1 s)."),
            click.option("--vary", multiple=True, metavar="NAME=RANGE",
                         help="A randomisation range of the model's worlds, e.g. friction=0.3 or mass=0.1 "
                              "(repeatable; friction, mass, com_offset, strength, joint_friction, posture)."))):
        command = option(command)
    return command


def _slope_range(text: str | None) -> tuple[float, float] | None:
    """--slopes LOW:HIGH as (low, high) degrees."""
    if text is None:
        return None
    low, sep, high = text.partition(":")
    try:
        bounds = (float(low), float(high)) if sep else None
    except ValueError:
        bounds = None
    if bounds is None or not all(math.isfinite(v) for v in bounds):
        raise CLIError(f"--slopes takes LOW:HIGH in degrees, e.g. -10:10, got {text!r}")
    if not -30 <= bounds[0] <= bounds[1] <= 30:
        raise CLIError(f"--slopes {text}: give LOW <= HIGH, both within -30 and 30 degrees, e.g. -10:10")
    return bounds


def _push_forces(text: str | None) -> tuple[float, ...] | None:
    """--pushes 10N or 5N,10N as magnitudes in newtons."""
    if text is None:
        return None
    forces = []
    for part in text.split(","):
        part = part.strip()
        number = part[:-1] if part[-1:] in ("N", "n") else part
        try:
            force = float(number)
        except ValueError:
            force = math.nan
        if not (math.isfinite(force) and 0 < force <= 1000):
            raise CLIError(f"--pushes takes forces in newtons above 0 (at most 1000), separated by commas, "
                           f"e.g. 10N or 5N,10N, got {text!r}")
        forces.append(force)
    return tuple(forces)


def _terrain_and_pushes(slope_range, pushes, push_directions, push_duration, vary) -> dict:
    """The options of _terrain_options as WalkTask fields, only those given."""
    if push_duration is not None and not (math.isfinite(push_duration) and push_duration > 0):
        raise CLIError(f"--push-duration must be a positive number of seconds, e.g. 0.1, got {push_duration}")
    if (push_directions is not None or push_duration is not None) and pushes is None:
        raise CLIError("--push-directions and --push-duration shape the pushes: give --pushes FORCE too, e.g. 10N")
    fields = {"slope_range": _slope_range(slope_range), "pushes": _push_forces(pushes),
              "push_directions": push_directions, "push_duration": push_duration,
              "world_ranges": _name_values(vary, option="--vary", form="NAME=RANGE", example="friction=0.3")}
    return {name: value for name, value in fields.items() if value is not None}


def _drawn_world(world, duration: float, worlds: dict, *, slope: float = 0.0, course: str | None = None):
    """``world`` with the drawn slope, pushes and ranges of ``worlds`` (_terrain_and_pushes) for episodes of
    ``duration`` s."""
    if not worlds:
        return world
    from dataclasses import replace

    from symgait.sim import ConfigError, with_terrain_and_pushes

    if world.randomization is None:
        raise CLIError("--nominal draws no world: drop it, or drop --slopes, --pushes and --vary")
    if "slope_range" in worlds and (slope != 0.0 or course is not None):
        raise CLIError("--slopes draws each episode's slope: give it without --slope or --course")
    try:
        randomization = with_terrain_and_pushes(world.randomization, duration, ranges=worlds.get("world_ranges"))
    except ValueError as exc:
        raise CLIError(f"--vary: {exc}") from None
    try:
        randomization = with_terrain_and_pushes(randomization, duration,
                                                **{k: v for k, v in worlds.items() if k != "world_ranges"})
    except ValueError as exc:
        raise CLIError(f"--push-duration: {exc}") from None
    try:
        return replace(world, randomization=randomization)
    except ConfigError as exc:
        raise CLIError(str(exc)) from None

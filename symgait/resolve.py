"""Turn what a user names on the command line into a controller or a gait.

Names: ``baseline`` (the hand-tuned CPG) and the other hand-tuned gaits of ``symgait.walking.HAND_TUNED``
(``cpg-short``, ``cpg-short-fb``), a ``gait.json`` or genome file, an exported controller
(``.py`` or ``.c``), ``best`` (the top of the latest run's hall of fame) or a run directory; and
``robotis``, the ROBOTIS framework's walking module, a controller that is no gait formula (its
parameters set by name, ``--param``).
A run's gait is a hall-of-fame rank, or ``"validated"``: the rank ``symgait validate`` chose.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ResolveError", "resolve_gait", "resolve_controller", "resolve_provenance", "robotis_params", "VALIDATED"]

VALIDATED = "validated"


class ResolveError(ValueError):
    """The named controller, run or file cannot be used; the message says why."""


def _read_json(path: Path):
    from symgait.runs import RunError, read_json

    try:
        return read_json(path, what="file")
    except RunError as exc:
        raise ResolveError(str(exc)) from None


def resolve_gait(name: str, *, rank: int | str = 1):
    """The GaitSpec behind a name (baseline, gait/genome JSON, best, run directory) and a label; rank
    (an int or ``VALIDATED``) picks a run's hall-of-fame entry."""
    from symgait.serialize import FormatError, gait_from_dict

    from symgait.walking import HAND_TUNED, hand_tuned_spec

    from symgait.walking import ROBOTIS

    if name == ROBOTIS:
        raise ResolveError(f"{ROBOTIS!r} is the ROBOTIS walking module, not a gait of formulas: it can be "
                           "simulated, ablated and replayed, not exported or evolved")
    is_run = name == "best" or Path(name).is_dir()
    if rank != 1 and not is_run:  # a rank picks a hall-of-fame entry: only runs have one
        raise ResolveError(f"--rank {rank} needs a run ('best' or a run directory), not {name!r}")
    if name == "baseline":
        return hand_tuned_spec(name), "baseline CPG"
    if name in HAND_TUNED:
        return hand_tuned_spec(name), name
    if is_run:
        from symgait.evolution import gait_from_run, validated_rank
        from symgait.runs import RunError

        run_dir = None if name == "best" else Path(name)
        try:
            if rank == VALIDATED:
                rank = validated_rank(run_dir)
            return gait_from_run(run_dir, rank=rank)
        except RunError as exc:
            raise ResolveError(str(exc)) from None
    path = Path(name)
    if path.suffix == ".json" and path.is_file():
        data = _read_json(path)
        try:
            if isinstance(data, dict) and data.get("format") == "symgait-gait/1":
                return gait_from_dict(data), path.stem
            from symgait.evolution import gait_from_genome_data

            return gait_from_genome_data(data, name=path.stem), path.stem
        except FormatError as exc:
            raise ResolveError(f"{path}: {exc}") from None
    if not path.exists():
        raise ResolveError(f"unknown controller {name!r}: not a hand-tuned gait "
                           f"({', '.join(HAND_TUNED)}), 'robotis', 'best', a run directory or an existing file")
    raise ResolveError(f"{name!r} is not a gait: give a .json gait or genome, or use it as an "
                       "exported controller (.py or .c)")


def robotis_params(values: dict[str, float] | None = None):
    """The walking module's parameters with ``values`` (name -> number) set; ResolveError names the fix."""
    from symgait.walking import RobotisParams

    try:
        return RobotisParams().with_values(values or {})
    except ValueError as exc:
        raise ResolveError(str(exc)) from None


def resolve_provenance(name: str, *, rank: int | str = 1):
    """The simulation a named gait was evolved and scored in (``symgait.export.Provenance``): a run's
    world configuration with the rank's validation figures when the run was validated; for anything
    else the default WorldConfig's, and it says so."""
    from symgait.export import Validation, default_provenance, world_provenance

    if not (name == "best" or Path(name).is_dir()):
        return default_provenance()
    from symgait.evolution import load_run, validated_rank, validation_row
    from symgait.runs import RunError, latest_run

    try:
        run_dir = latest_run() if name == "best" else Path(name)
        if rank == VALIDATED:
            rank = validated_rank(run_dir)
        world = load_run(run_dir).settings.task.world_configs()[0]
        row = validation_row(run_dir, rank)
    except RunError as exc:
        raise ResolveError(str(exc)) from None
    validation = None
    if row is not None:
        try:
            velocity = row["mean_velocity"]
            validation = Validation(rank=int(rank), walked=int(row["walked"]), episodes=int(row["episodes"]),
                                    mean_velocity=None if velocity is None else float(velocity),
                                    seed=int(row["seed"]), duration=float(row["duration"]),
                                    terrain=str(row.get("terrain") or ""))
        except (TypeError, ValueError):
            raise ResolveError(f"{run_dir}/validation.json has a malformed row for rank {rank}; run "
                               f"`symgait validate {run_dir}` again") from None
    return world_provenance(world, f"run {run_dir.name}, its world configuration", validation)


def resolve_controller(name: str, *, rank: int | str = 1, fixed_inputs: dict[str, float] | None = None,
                       params: dict[str, float] | None = None):
    """A controller object (reset/step) and a label for a name; exported .py/.c files load as code.

    fixed_inputs: feedback input -> constant it reads instead of its sensor (formulas only);
    params: parameter -> value of the ``robotis`` controller (it only)."""
    from symgait.walking import ROBOTIS, RobotisController

    if params and name != ROBOTIS:
        raise ResolveError(f"--param sets parameters of the {ROBOTIS!r} controller only, not of {name!r}")
    if name == ROBOTIS:
        if rank != 1:
            raise ResolveError(f"--rank {rank} needs a run ('best' or a run directory), not {ROBOTIS!r}")
        if fixed_inputs:
            raise ResolveError(f"inputs can be fixed only in formulas, not in {ROBOTIS!r}; "
                               "its balance is --param balance_enable=0")
        settings = robotis_params(params)
        changed = settings.overrides()
        label = ROBOTIS + ("" if not changed else " " + " ".join(f"{k}={v:g}" for k, v in changed.items()))
        return RobotisController(settings), label
    path = Path(name)
    if path.suffix in (".py", ".c") and fixed_inputs:
        raise ResolveError(f"inputs can be fixed only in formulas, not in exported code ({path.name}): "
                           "name the run, 'best' or a gait or genome .json instead")
    if path.suffix in (".py", ".c"):
        if rank != 1:
            raise ResolveError(f"--rank {rank} needs a run ('best' or a run directory), not {path.name}")
        if not path.is_file():
            raise ResolveError(f"controller file {path} does not exist")
        from symgait.ccompile import CBuildError
        from symgait.export import ExportError, load_controller

        try:
            return load_controller(path), path.name
        except (ExportError, CBuildError) as exc:
            raise ResolveError(str(exc)) from None
    from symgait.walking import FormulaController

    spec, label = resolve_gait(name, rank=rank)
    if fixed_inputs:
        try:
            spec = spec.with_inputs_fixed(fixed_inputs)
        except ValueError as exc:
            raise ResolveError(str(exc)) from None
        label += " with " + ", ".join(f"{k}={v:g}" for k, v in fixed_inputs.items())
    return FormulaController(spec), label

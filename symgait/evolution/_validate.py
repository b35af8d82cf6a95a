"""Choosing a run's gait on validation worlds: every hall-of-fame entry on N longer randomised episodes.

The hall of fame ranks gaits by their training fitness: K short episodes (12 s in the quick preset)
on worlds drawn from the run's seed. Two ways a gait can rank first there and still not walk: it falls
after the training episode's end, or it turns, and over 30 s its sideways drift takes it out of the
world. Both show only on longer episodes, so ``validate_run`` scores every entry on ``episodes``
randomised worlds of ``duration`` s drawn from a validation seed that is not the run's, and picks the
entry that walks (>= ``WALKS_RATE`` of the worlds), then the one that walks most of them, then the
fastest. The held-out worlds of a claim must be drawn from yet another seed: the validation worlds have
taken part in the choice.

The result is written to the run directory as ``validation.json``; nothing else of the run changes.
``validated_rank`` reads the choice back (``--rank validated``), and refuses it once the hall of fame it
was made on has changed (a resumed run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from symgait.runs import EVALUATION_SEED, VALIDATION_SEED, RunError, latest_run, read_json, write_json
from symgait.walking import FormulaController, WALKS_RATE, run_rate

from ._results import gait_from_run, ranked_entries
from ._runner import load_run

__all__ = ["VALIDATION_FILE", "RunValidation", "choose_rank", "validate_run", "validated_rank", "validation_row",
           "refuse_training_seed"]

VALIDATION_FILE = "validation.json"
VALIDATION_FORMAT = "symgait-validation/1"


@dataclass(frozen=True)
class RunValidation:
    """rows: one dict per hall-of-fame rank (its training fitness and its validation figures: worlds
    walked by the walking criterion, the checks the others failed first, median gait figures);
    chosen: the rank picked (1-based)."""

    run_dir: Path
    seed: int
    episodes: int
    duration: float
    model: str
    rows: list
    chosen: int
    criterion: dict | None = None   # the walking criterion's thresholds (``symgait.walking.WALKING``)
    # The validation worlds' randomisation when they draw a slope or a push (None: the model's own worlds).
    worlds: dict | None = None

    def to_dict(self) -> dict:
        extra = {} if self.worlds is None else {"worlds": self.worlds}
        return {"format": VALIDATION_FORMAT, "run": str(self.run_dir), "seed": self.seed,
                "episodes": self.episodes, "duration": self.duration, "model": self.model,
                "rule": (f"the rank that walks (>= {WALKS_RATE:.0%} of the worlds), then walks most worlds, "
                         "then has the highest mean velocity"),
                "criterion": self.criterion, "chosen_rank": self.chosen, "rows": self.rows, **extra}


def choose_rank(rows: list) -> int:
    """The rank of the row that walks, then walks most worlds, then is fastest; of equal rows the
    first (the fitter in training)."""
    if not rows:
        raise ValueError("no rows to choose from")

    def preference(row: dict) -> tuple:
        velocity = row["mean_velocity"]
        return (row["walks"], row["walked"], -math.inf if velocity is None else velocity)

    return max(rows, key=preference)["rank"]  # max keeps the first of equal maxima


def refuse_training_seed(state, seed: int, *, use: str, other: int) -> None:
    """RunError if ``seed`` is the run's own (``state`` from ``load_run``), whose worlds it trained on."""
    if seed == state.settings.seed:
        raise RunError(f"--seed {seed} is the run's own seed, whose worlds it trained on: {use} another seed "
                       f"(e.g. {other}); validation is on {VALIDATION_SEED}, a claim on {EVALUATION_SEED} by default")


def validate_run(run_dir: Path | None, world, *, episodes: int, duration: float, seed: int,
                 write: bool = True, criterion=None) -> RunValidation:
    """Score every hall-of-fame entry of a run (None: the latest) on ``episodes`` randomised worlds of
    ``world`` drawn from ``seed`` (not the run's own seed, whose worlds it trained on), each ``duration``
    s long, and choose one; written to ``RUN/validation.json`` unless ``write`` is False. ``criterion``:
    the walking criterion (None: ``symgait.walking.WALKING``, the one every command uses)."""
    from symgait.walking import WALKING

    criterion = WALKING if criterion is None else criterion
    run_dir = latest_run() if run_dir is None else Path(run_dir)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise RunError(f"--episodes must be an integer >= 1, got {episodes!r}")
    if not duration > 0:
        raise RunError(f"--duration must be > 0 s, got {duration!r}")
    state = load_run(run_dir)
    refuse_training_seed(state, seed, use="validate on", other=VALIDATION_SEED)
    entries = ranked_entries(state)
    if not entries:
        raise RunError(f"run {run_dir} has no hall of fame yet")
    rows = []
    for rank, entry in enumerate(entries, start=1):
        spec, _ = gait_from_run(run_dir, rank=rank)
        rate = run_rate(FormulaController(spec), world, duration, episodes=episodes, seed=seed, criterion=criterion)
        rows.append({"rank": rank, "fitness": float(entry.fitness), **rate.row()})
        thresholds = rate.criterion_dict()
    result = RunValidation(run_dir, seed, episodes, float(duration), world.model_version, rows, choose_rank(rows),
                           {k: v for k, v in thresholds.items() if k != "stride_duration"}, _drawn_worlds(world))
    if write:
        write_json(run_dir / VALIDATION_FILE, result.to_dict())
    return result


def _drawn_worlds(world) -> dict | None:
    drawn = world.randomization
    if drawn is None or (drawn.slope_range is None and not drawn.push_forces):
        return None
    return drawn.to_dict()


def _current_validation(run_dir: Path) -> dict:
    """The run's validation file, checked against the run's hall of fame as it is now: a run resumed
    since has other entries, and its choice must be made again."""
    path = run_dir / VALIDATION_FILE
    if not path.is_file():
        raise RunError(f"run {run_dir} has not been validated: run `symgait validate {run_dir}` first")
    data = read_json(path, what="validation file")
    data = data if isinstance(data, dict) else {}
    rows, chosen = data.get("rows"), data.get("chosen_rank")
    if data.get("format") != VALIDATION_FORMAT or not isinstance(rows, list) \
            or isinstance(chosen, bool) or not isinstance(chosen, int) or not 1 <= chosen <= len(rows):
        raise RunError(f"{path} is not a {VALIDATION_FORMAT} file with a chosen rank among its rows; "
                       f"run `symgait validate {run_dir}` again")
    entries = ranked_entries(load_run(run_dir))
    try:
        validated = [float(row["fitness"]) for row in rows]
    except (TypeError, KeyError, ValueError):
        raise RunError(f"{path} has rows without a fitness; run `symgait validate {run_dir}` again") from None
    if validated != [float(entry.fitness) for entry in entries]:
        raise RunError(f"{path} was written for another hall of fame than run {run_dir} has now (resumed "
                       f"since?): run `symgait validate {run_dir}` again")
    return data


def validated_rank(run_dir: Path | None) -> int:
    """The rank chosen by the last ``validate_run`` of a run (None: the latest), checked against the run's
    hall of fame as it is now: a run resumed since has other entries, and its choice must be made again."""
    run_dir = latest_run() if run_dir is None else Path(run_dir)
    return _current_validation(run_dir)["chosen_rank"]


def _terrain_text(worlds) -> str:
    """What the validation worlds drew beyond the model's own randomisation (``Randomization.drawn_terrain``),
    e.g. "slopes drawn in [-10, +10] degrees, pushed by 10 N"; "" when they drew neither or the file does not say."""
    from symgait.sim import Randomization

    try:
        return ", ".join(Randomization(**worlds).drawn_terrain()) if isinstance(worlds, dict) else ""
    except (TypeError, ValueError):
        return ""


def validation_row(run_dir: Path | None, rank: int) -> dict | None:
    """A rank's validation figures (``rank``, ``walked``, ``episodes``, ``mean_velocity``) with the
    validation's ``seed``, ``duration`` and ``terrain`` (what its worlds drew: slopes, pushes; "" for
    the model's own worlds), or None when the run has no validation of its hall of fame as it is now."""
    run_dir = latest_run() if run_dir is None else Path(run_dir)
    try:
        data = _current_validation(run_dir)
    except RunError:
        return None
    for row in data["rows"]:
        if isinstance(row, dict) and row.get("rank") == rank:
            return {"rank": rank, "walked": row.get("walked"), "episodes": row.get("episodes"),
                    "mean_velocity": row.get("mean_velocity"), "seed": data.get("seed"),
                    "duration": data.get("duration"), "terrain": _terrain_text(data.get("worlds"))}
    return None

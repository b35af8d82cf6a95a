"""Progress of an evolution on the terminal: a live bar (rich) or one log line per generation."""

from __future__ import annotations

import sys
import time

__all__ = ["BarProgress", "LogProgress", "format_record"]


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def _extras(record: dict) -> str:
    """Budget, screen and tuning counts, for the runs that have them."""
    text = ""
    if record.get("budget") is not None:
        text += f"  episodes {record.get('episodes_total', 0):.0f}/{record['budget']:g}"
    if record.get("screened"):
        text += f"  promoted {record.get('promoted', 0)}/{record['screened']}"
    if record.get("tuning_evaluations"):
        text += f"  tuning {record['tuning_evaluations']}"
    if record.get("restarted"):
        text += "  stagnant: restarting from random trees"
    return text


def format_record(record: dict) -> str:
    return (f"gen {record['generation']:>3}  best {_num(record.get('hof_best_fitness'), '+.3f')}  "
            f"median {_num(record.get('median'), '+.3f')}  velocity {_num(record.get('best_velocity'), '.4f')} m/s  "
            f"evals {record['evaluations']:>3} ({_num(record.get('evaluations_per_second'), '.2f')}/s)  "
            f"cache hits {record['cache_hits']}  size {record['mean_size']:.1f}{_extras(record)}")


class LogProgress:
    """One plain line per generation (``--quiet``, or when stderr is not a terminal)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self._t0 = time.perf_counter()
        self._done = self._total = 0

    def start(self, *, done: float, total: float, unit: str = "generations") -> None:
        self._done, self._total = done, total
        self._t0 = time.perf_counter()
        what = f"episode {done:.0f}/{total:g} of the budget" if unit == "episodes" else f"generation {done}/{total}"
        print(f"evolving: {what}", file=self.stream, flush=True)

    def generation(self, record: dict) -> None:
        self._done += 1
        print(format_record(record), file=self.stream, flush=True)

    def finish(self) -> None:
        print(f"done in {time.perf_counter() - self._t0:.1f} s", file=self.stream, flush=True)


class BarProgress:
    """A live bar: generations (or, with a budget, episodes) done, ETA, best fitness and velocity,
    evaluations per second."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        self._progress = Progress(TextColumn("[bold]evolve"), BarColumn(), MofNCompleteColumn(),
                                  TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                                  TextColumn("{task.fields[status]}"), console=Console(stderr=True),
                                  transient=False)
        self._task = None
        self._unit = "generations"

    def start(self, *, done: float, total: float, unit: str = "generations") -> None:
        self._unit = unit
        self._progress.start()
        self._task = self._progress.add_task("evolve", total=total, completed=done, status="")

    def generation(self, record: dict) -> None:
        status = (f"best {_num(record.get('hof_best_fitness'), '+.3f')}  "
                  f"v {_num(record.get('best_velocity'), '.4f')} m/s  "
                  f"{_num(record.get('evaluations_per_second'), '.2f')} evals/s{_extras(record)}")
        if self._unit == "episodes":
            self._progress.update(self._task, completed=record.get("episodes_total", 0), status=status)
        else:
            self._progress.update(self._task, advance=1, status=status)

    def finish(self) -> None:
        self._progress.stop()

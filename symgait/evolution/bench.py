"""``bench evolve``: what a generation costs besides its evaluations, and the process pool's speed-up.

Runs the same small seeded evolution (real DART episodes) twice, in-process and on a pool of two
workers, in temporary run directories. overhead_share is, over the pool run's generations after
the first (whose time includes starting the workers), the share of each generation's wall time
spent outside the evaluation map: variation, selection, bookkeeping, checkpoint and history writes.
speedup_2_workers is the serial run's evaluation time over the pool run's, for those generations.
Episodes end early when a gait falls, so a generation's evaluations differ in cost and the pool waits
for the last one: a population much larger than the number of workers keeps that tail small.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

__all__ = ["bench_evolve", "bench_gp"]


def bench_evolve(*, population: int = 24, generations: int = 3, duration: float = 4.0, seed: int = 0) -> dict:
    from ._runner import EvaluatorOptions, read_history_records, start_run
    from ._settings import settings_from_preset

    settings = settings_from_preset("quick", population=population, generations=generations,
                                    duration=duration, seed=seed)
    runs = {}
    with tempfile.TemporaryDirectory(prefix="symgait-bench-") as tmp:
        for label, workers in (("serial", 0), ("pool", 2)):
            state = start_run(settings, Path(tmp) / label, options=EvaluatorOptions(workers=workers))
            runs[label] = read_history_records(state.run_dir, state.engine.generation)[1:]
    pool, serial = runs["pool"], runs["serial"]
    wall = sum(r["wall_seconds"] for r in pool)
    evaluation = sum(r["evaluation_seconds"] for r in pool)
    serial_eval = sum(r["evaluation_seconds"] for r in serial)
    return {
        "overhead_share": (wall - evaluation) / wall if wall > 0 else None,
        "speedup_2_workers": serial_eval / evaluation if evaluation > 0 else None,
        "generation_wall_s": wall / len(pool) if pool else None,
        "outside_evaluation_s_per_generation": (wall - evaluation) / len(pool) if pool else None,
        "evaluations_measured": sum(r["evaluations"] for r in pool),
        "population": population, "episode_s": duration,
    }


def bench_gp(*, run_dir: Path | None = None, population: int = 16, generations: int = 3,
             duration: float = 3.0, seed: int = 0, workers: int | None = None,
             synthetic: bool = True) -> dict:
    """``bench gp``: the GP engine's share of a real gait evolution's wall time.

    With ``run_dir``, from that run's history.jsonl; otherwise from a new seeded evolution on the
    quick preset (``population``, ``generations``, ``duration`` s episodes, real DART episodes on
    ``workers`` processes, default one per core) in a temporary directory. A short evolution
    of short episodes gives the engine a larger share than a study run. ``synthetic`` adds the
    engine's worst case (``symgait.gp.bench.bench_gp_synthetic``), keys prefixed ``synthetic_``.
    """
    from symgait.gp.bench import bench_gp_synthetic, engine_share, history_records

    from ._runner import EvaluatorOptions, read_history_records, start_run
    from ._settings import settings_from_preset

    if run_dir is not None:
        records = history_records(run_dir)
        report = {**engine_share(records, where=str(run_dir)), "source": f"history of {run_dir}"}
    else:
        settings = settings_from_preset("quick", population=population, generations=generations,
                                        duration=duration, seed=seed)
        with tempfile.TemporaryDirectory(prefix="symgait-bench-gp-") as tmp:
            state = start_run(settings, Path(tmp) / "run", options=EvaluatorOptions(workers=workers))
            records = read_history_records(state.run_dir, state.engine.generation)
        report = {**engine_share(records, where="bench evolution"),
                  "source": f"new evolution: quick preset, population {population}, {generations} "
                            f"generations, {duration:g} s episodes, seed {seed}, "
                            f"{'default' if workers is None else workers} workers"}
    if synthetic:
        from symgait.gp import PrimitiveSet
        from symgait.walking import FEEDBACK_INPUTS, PHASE

        report.update(bench_gp_synthetic(primitives=PrimitiveSet.gait(phase=PHASE, inputs=FEEDBACK_INPUTS,
                                                                      feedback=True)))
    return report

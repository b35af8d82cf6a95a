"""Benchmark of the GP engine's own cost (``symgait bench gp``).

The engine runs a gait-like configuration (5 leg-DOF slots, phase and sensory terminals) on a
trivial task, ``bloat_fitness``: complexity plus a hash of the genome in [0, 1). It costs
microseconds, keeps the population diverse, and rewards size, so the trees grow towards the size
limits: the engine cost measured is that of the largest genomes the configuration allows (a
realistic task with parsimony pressure keeps them smaller and cheaper). The engine's time per generation
(variation, selection, cache and bookkeeping, i.e. everything in ask/tell) is compared with a
generation whose evaluations take 1 s each on 2 workers: ``population * 1 s / 2``.
"""

from __future__ import annotations

import time
import zlib

from symgait.gp._config import GPConfig, PrimitiveSet
from symgait.gp._engine import GPEngine
from symgait.gp._evolve import evolve
from symgait.gp._genome import Genome

__all__ = ["bench_gp", "hash_fitness", "bloat_fitness"]

EVALUATION_SECONDS = 1.0
WORKERS = 2


def hash_fitness(genome: Genome) -> float:
    """A deterministic pseudo-random fitness in [0, 1) (costs microseconds)."""
    return (zlib.crc32(genome.key.encode()) % 1_000_003) / 1_000_003


def bloat_fitness(genome: Genome) -> float:
    """Complexity plus ``hash_fitness``: bigger is fitter, ties broken pseudo-randomly."""
    return genome.complexity + hash_fitness(genome)


def bench_gp(population: int = 200, generations: int = 5, *, seed: int = 0,
             feedback: bool = True) -> dict:
    """Engine seconds per generation and their share of a 1 s-per-evaluation, 2-worker generation."""
    if isinstance(population, bool) or not isinstance(population, int) or population < 2:
        raise ValueError(f"population must be an integer >= 2, got {population!r}")
    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 1:
        raise ValueError(f"generations must be an integer >= 1, got {generations!r}")
    config = GPConfig(primitives=PrimitiveSet.gait(feedback=feedback), population_size=population)
    start = time.perf_counter()
    engine = GPEngine(config=config, seed=seed)
    init_seconds = time.perf_counter() - start
    result = evolve(bloat_fitness, engine=engine, generations=generations)
    history = result.history
    engine_total = sum(s.engine_seconds for s in history) - init_seconds
    per_generation = engine_total / len(history)
    evaluation_wall = population * EVALUATION_SECONDS / WORKERS
    evaluations = sum(s.evaluations for s in history)
    return {
        "population": population,
        "generations": len(history),
        "slots": len(config.slots),
        "feedback": feedback,
        "init_seconds": init_seconds,
        "engine_seconds_per_generation": per_generation,
        "engine_seconds_max_generation": max(s.engine_seconds for s in history[1:]) if len(history) > 1
        else per_generation,
        "evaluation_wall_seconds_model": evaluation_wall,
        "overhead_share": per_generation / (per_generation + evaluation_wall),
        "evaluations": evaluations,
        "cache_hits": sum(s.cache_hits for s in history),
        "mean_size_last_generation": history[-1].mean_size,
        "size_limit": config.max_size * len(config.slots),
        "mean_depth_last_generation": history[-1].mean_depth,
    }

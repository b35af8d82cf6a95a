"""Claims as rates: a controller "walks" a world when most of N randomised episodes walk.

One deterministic episode is an anecdote: near a gait's limits the outcome turns on a 0.3 % change
of one amplitude. So a controller walks a condition when at least ``WALKS_RATE`` of N randomised
episodes (seeds ``episode_seed(seed, condition, k)``) neither fall nor go slower than
``WALKING_VELOCITY``, and every rate is given with its 95 % Wilson score interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["WALKING_VELOCITY", "WALKS_RATE", "walked", "wilson_interval", "EpisodeRate", "run_rate"]

WALKING_VELOCITY = 0.01  # m/s: slower than this (a quarter of the CPG's speed) is standing, not walking
WALKS_RATE = 0.8         # a controller walks a condition when at least this share of its episodes walk
_Z95 = 1.959963984540054


def walked(result, *, min_velocity: float = WALKING_VELOCITY) -> bool:
    """An episode walked: valid, no fall, and forward progress of at least ``min_velocity``.

    ``result`` is an EpisodeResult or a row of a results table (where a missing value is NaN).
    """
    invalid, velocity = result.invalid, result.velocity
    return (not (isinstance(invalid, str) and invalid) and not result.fell and velocity is not None
            and velocity == velocity and velocity >= min_velocity)


def wilson_interval(successes: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial rate (95 % by default); (0, 1) for n = 0."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= successes <= n:
        raise ValueError(f"successes={successes} must be within 0..n={n}")
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class EpisodeRate:
    """N episodes of one controller on one condition, and their walking rate."""

    results: tuple
    seeds: tuple[int, ...]
    min_velocity: float = WALKING_VELOCITY

    @property
    def n(self) -> int:
        return len(self.results)

    @property
    def successes(self) -> int:
        return sum(walked(r, min_velocity=self.min_velocity) for r in self.results)

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else 0.0

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.n)

    @property
    def walks(self) -> bool:
        return self.n > 0 and self.rate >= WALKS_RATE

    def mean(self, key: str) -> float | None:
        values = [getattr(r, key) for r in self.results if getattr(r, key) is not None]
        return sum(values) / len(values) if values else None

    def summary(self) -> dict:
        lo, hi = self.interval
        return {"episodes": self.n, "walked": self.successes, "success_rate": self.rate,
                "success_interval": [lo, hi], "walks": self.walks,
                "criterion": f"valid, no fall and velocity >= {self.min_velocity} m/s; walks at >= {WALKS_RATE:.0%}",
                "fall_rate": sum(bool(r.fell) for r in self.results) / self.n if self.n else 0.0,
                "mean_velocity": self.mean("velocity"), "mean_distance": self.mean("distance")}


def run_rate(controller, config, duration: float, *, episodes: int, seed: int = 0, condition: int = 0,
             record: bool = False, min_velocity: float = WALKING_VELOCITY) -> EpisodeRate:
    """``episodes`` randomised episodes of ``controller`` on ``config`` (seeds from seed and condition)."""
    from symgait.sim import Simulation, episode_seed

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    sim = Simulation(config)
    seeds = tuple(episode_seed(seed, condition, k) for k in range(episodes))
    results = tuple(sim.run(controller, duration, record=record, seed=s) for s in seeds)
    return EpisodeRate(results, seeds, min_velocity)

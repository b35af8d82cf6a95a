"""Selection: tournaments with parsimony pressure, and elitism.

Order of merit: higher fitness first; equal fitness goes to the smaller genome (lexicographic
parsimony), then to the earlier index, so ties are deterministic. On top of that, Luke and Panait's
double tournament: two fitness-tournament winners meet in a size tournament where the smaller one
wins with probability D / 2 (``GPConfig.parsimony``; D = 1 switches it off).
"""

from __future__ import annotations

import numpy as np

__all__ = ["merit_order", "tournament", "select_parent", "elite_indices"]


def merit_order(fitness: np.ndarray, complexity: np.ndarray) -> np.ndarray:
    """Indices from best to worst (fitness descending, complexity ascending, index ascending)."""
    return np.lexsort((np.arange(len(fitness)), complexity, -fitness))


def tournament(rng: np.random.Generator, fitness: np.ndarray, complexity: np.ndarray, size: int) -> int:
    entrants = rng.integers(len(fitness), size=size)
    best = int(entrants[0])
    for i in entrants[1:]:
        i = int(i)
        if (fitness[i] > fitness[best]
                or (fitness[i] == fitness[best] and (complexity[i], i) < (complexity[best], best))):
            best = i
    return best


def select_parent(rng: np.random.Generator, fitness: np.ndarray, complexity: np.ndarray, *,
                  tournament_size: int, parsimony: float) -> int:
    first = tournament(rng, fitness, complexity, tournament_size)
    if parsimony <= 1.0:
        return first
    second = tournament(rng, fitness, complexity, tournament_size)
    if complexity[first] == complexity[second]:
        return first
    small, large = (first, second) if complexity[first] < complexity[second] else (second, first)
    return small if rng.random() < parsimony / 2.0 else large


def elite_indices(fitness: np.ndarray, complexity: np.ndarray, keys: list[str], count: int) -> list[int]:
    """The ``count`` best distinct genomes (by key), best first."""
    chosen, seen = [], set()
    for i in merit_order(fitness, complexity):
        if len(chosen) == count:
            break
        if keys[i] not in seen:
            seen.add(keys[i])
            chosen.append(int(i))
    return chosen

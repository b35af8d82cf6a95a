"""A task's terrain and disturbances: the slope range, the pushes and the model's ranges its worlds draw.

``WalkTask`` holds them as plain data (``slope_range``, ``pushes``, ``push_directions``, ``push_duration``,
``world_ranges``); here they are checked and turned into each condition's ``symgait.sim.Randomization``
(numpy only: the task side loads no DART). Every draw comes from the episode's seed, so a run on such worlds
is bit-identical for any number of workers and after a resume, as any other run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

from symgait.quoting import quoted
from symgait.sim.versions import LEGACY_MODEL

__all__ = ["check_terrain_and_pushes", "with_task_worlds"]


def check_terrain_and_pushes(task) -> None:
    """The task's slope range, pushes and randomisation ranges, as tuples and floats; ValueError otherwise."""
    if task.slope_range is not None:
        bounds = task.slope_range
        if not (isinstance(bounds, (list, tuple)) and len(bounds) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in bounds)
                and -30 <= bounds[0] <= bounds[1] <= 30):
            raise ValueError(f"slope_range must be null or [low, high] degrees with low <= high within +/-30, "
                             f"got {quoted(bounds)}")
        object.__setattr__(task, "slope_range", (float(bounds[0]), float(bounds[1])))
    pushes = task.pushes
    if not (isinstance(pushes, (list, tuple)) and all(
            isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f) and f > 0 for f in pushes)):
        raise ValueError(f"pushes must be a list of push magnitudes in newtons, each > 0, got {quoted(pushes)}")
    object.__setattr__(task, "pushes", tuple(float(f) for f in pushes))
    from symgait.sim import PUSH_DIRECTIONS  # numpy only, no DART

    if task.push_directions not in PUSH_DIRECTIONS:
        raise ValueError(f"push_directions must be one of {', '.join(PUSH_DIRECTIONS)}, "
                         f"got {quoted(task.push_directions)}")
    duration = task.push_duration
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
            math.isfinite(duration) and 0 < duration <= task.duration / 2):
        raise ValueError(f"push_duration must be a number of seconds > 0 and at most half the episode "
                         f"({task.duration:g} s), got {quoted(duration)}")
    if not isinstance(task.world_ranges, Mapping):
        raise ValueError(f"world_ranges must be an object of range names and values, got {quoted(task.world_ranges)}")
    object.__setattr__(task, "world_ranges", dict(task.world_ranges))
    if task.sim_model == LEGACY_MODEL and (task.slope_range is not None or task.pushes or task.world_ranges):
        raise ValueError(f"the {LEGACY_MODEL} model scores one nominal world: it draws no slopes, pushes or "
                         "ranges; use the current model")
    if task.sim_model != LEGACY_MODEL and (task.pushes or task.world_ranges):
        from symgait.sim import Randomization, with_terrain_and_pushes

        try:  # the simulation's own checks of the ranges' names and values (numpy only, no DART)
            with_terrain_and_pushes(Randomization(), task.duration, pushes=task.pushes,
                                    push_directions=task.push_directions, push_duration=task.push_duration,
                                    ranges=task.world_ranges)
        except ValueError as exc:
            raise ValueError(f"world_ranges: {exc}" if task.world_ranges else str(exc)) from None


def with_task_worlds(task, config, *, drawn_slope: bool):
    """A condition's world with the task's pushes, ranges and (drawn_slope) slope range."""
    from symgait.sim import with_terrain_and_pushes

    if config.randomization is None:
        return config
    randomization = with_terrain_and_pushes(
        config.randomization, task.duration, slope_range=task.slope_range if drawn_slope else None,
        pushes=task.pushes, push_directions=task.push_directions, push_duration=task.push_duration,
        ranges=task.world_ranges)
    return config if randomization is config.randomization else replace(config, randomization=randomization)

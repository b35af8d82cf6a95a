"""How much the process pool buys: speed-up over serial, spawn start-up and per-item overhead.

The work is a pure-Python loop of fixed cost (not a sleep), calibrated in this process to take
``seconds_per_item``, so the speed-up measures real CPU parallelism on this machine.
"""

from __future__ import annotations

import os
import time

from symgait.evaluation._base import SerialEvaluator
from symgait.evaluation._pool import ProcessPoolEvaluator

__all__ = ["bench_pool"]


def spin(iterations: int) -> int:
    """CPU-bound work of fixed cost; returns a checksum so the result can be compared."""
    total = 0
    for i in range(iterations):
        total = (total + i * i) % 1_000_003
    return total


def noop(item):
    return item


def _calibrate(seconds: float) -> int:
    iterations = 20_000
    while True:
        start = time.perf_counter()
        spin(iterations)
        elapsed = time.perf_counter() - start
        if elapsed > 0.05:
            return max(1, int(iterations * seconds / elapsed))
        iterations *= 4


def bench_pool(seconds_per_item: float = 0.5, items: int = 8, *, repeats: int = 2,
               overhead_items: int = 500) -> dict:
    """Time ``items`` CPU-bound items serially and on ``ProcessPoolEvaluator(2)``.

    Serial and pool runs alternate ``repeats`` times and the fastest of each counts, which damps
    the noise of other load on a shared machine. Keys: ``speedup_2_workers`` (serial / pool wall
    time, pool already started), ``spawn_startup_s`` (constructor until both workers are ready),
    ``overhead_ms_per_item`` (round trip of a no-op item through a 1-worker pool, chunksize 1),
    ``overhead_ms_per_item_chunk8`` (the same with chunksize 8), the wall times, the calibrated
    loop length and the 1-minute load average before the run (other load makes the ratio noisy).
    """
    if seconds_per_item <= 0 or items < 1 or repeats < 1 or overhead_items < 1:
        raise ValueError("seconds_per_item must be > 0; items, repeats and overhead_items >= 1")
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    iterations = _calibrate(seconds_per_item)
    work = [iterations] * items

    start = time.perf_counter()
    with ProcessPoolEvaluator(2) as pool:
        pool._await_ready()
        startup_s = time.perf_counter() - start
        pool.map(spin, [1, 1])  # both workers import fn's module before the clock starts
        serial_times, pool_times = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            serial = SerialEvaluator().map(spin, work)
            serial_times.append(time.perf_counter() - start)
            start = time.perf_counter()
            parallel = pool.map(spin, work)
            pool_times.append(time.perf_counter() - start)
            if parallel != serial:
                raise RuntimeError("the pool's results differ from the serial ones")

    overhead = {}
    for chunksize in (1, 8):
        with ProcessPoolEvaluator(1, chunksize=chunksize) as pool:
            pool.map(noop, [0])
            start = time.perf_counter()
            pool.map(noop, range(overhead_items))
            overhead[chunksize] = (time.perf_counter() - start) / overhead_items * 1e3
    return {
        "seconds_per_item": seconds_per_item,
        "items": items,
        "repeats": repeats,
        "loop_iterations": iterations,
        "serial_s": min(serial_times),
        "pool_2_workers_s": min(pool_times),
        "speedup_2_workers": min(serial_times) / min(pool_times),
        "spawn_startup_s": startup_s,
        "overhead_ms_per_item": overhead[1],
        "overhead_ms_per_item_chunk8": overhead[8],
        "cpu_count": os.cpu_count(),
        "load_average_before": load_before,
    }

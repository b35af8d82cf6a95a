"""Re-tune the hand-tuned CPG on the current model: a grid over some of its parameters (by default its knee
flexion and its sway, the tuning for mx28-motor/3), the others kept (results/cpg_tuning/README.md).

Each point walks K randomised worlds of the tuning seed (12: no run, choice or claim uses it), judged by
the walking criterion; the chosen point walks the most worlds, then goes fastest. Usage (from the
checkout, symgait installed):

    python results/cpg_tuning/grid_stepping.py --seed 12 --episodes 3 --duration 20 --out results/cpg_tuning/grid_<commit>.jsonl
    python results/cpg_tuning/grid_stepping.py --grid lean=0.05,0.1 compass=0.2,0.25 --out ...
"""

import symgait  # noqa: F401  (pins the BLAS kernels before numpy loads)

import argparse
import itertools
import json
from pathlib import Path

from symgait.sim import WorldConfig
from symgait.walking import BASELINE, baseline_controller, run_rate

DEFAULT_GRID = {"flexion": (0.5, 0.6, 0.7, 0.8), "balance": (0.16, 0.2, 0.24)}


def _grid(items):
    if not items:
        return DEFAULT_GRID
    grid = {}
    for item in items:
        name, _, values = item.partition("=")
        if name not in BASELINE.as_dict() or not values:
            raise SystemExit(f"--grid takes NAME=V1,V2,... with NAME a CPG parameter ({', '.join(BASELINE.as_dict())})")
        grid[name] = tuple(float(v) for v in values.split(","))
    return grid


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--grid", nargs="*", default=None, help="NAME=V1,V2,... per parameter (default flexion x balance)")
    args = ap.parse_args()
    grid = _grid(args.grid)
    best = None
    with args.out.open("w", encoding="utf-8") as log:
        for values in itertools.product(*grid.values()):
            point = dict(zip(grid, values))
            params = BASELINE.replace(**point)
            rate = run_rate(baseline_controller(params), WorldConfig(), args.duration, episodes=args.episodes,
                            seed=args.seed)
            velocity = sum(r.velocity for r in rate.results) / rate.n
            row = {**point, "walked": rate.successes, "episodes": rate.n,
                   "velocity": velocity, "per_episode": [
                       {"fell": r.fell, "swing_clearance": r.swing_clearance, "duty_factor": r.duty_factor,
                        "stride_duration": r.stride_duration, "heading_change": r.heading_change,
                        "velocity": r.velocity} for r in rate.results]}
            log.write(json.dumps(row) + "\n")
            log.flush()
            if best is None or (row["walked"], row["velocity"]) > (best["walked"], best["velocity"]):
                best = row
    print(json.dumps({"chosen": {name: best[name] for name in grid},
                      "walked": best["walked"], "velocity": best["velocity"]}))


if __name__ == "__main__":
    main()

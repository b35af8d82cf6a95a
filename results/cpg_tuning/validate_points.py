"""Choose among grid points of the hand-tuned CPG on validation worlds (results/cpg_tuning/README.md).

Each point walks K randomised worlds of the validation seed (1000, as ``symgait validate``), judged by
the walking criterion; the choice walks the most worlds, then goes fastest. With ``--seed 2000`` (the
claims' held-out seed) it measures the chosen points' held-out rates. Usage (from the checkout):

    python results/cpg_tuning/validate_points.py --point lean=0.05,compass=0.15 --point lean=0.1,compass=0.15
"""

import symgait  # noqa: F401  (pins the BLAS kernels before numpy loads)

import argparse
import json

from symgait.sim import WorldConfig
from symgait.walking import BASELINE, baseline_controller, run_rate


def _point(text):
    point = {}
    for item in text.split(","):
        name, _, value = item.partition("=")
        if name not in BASELINE.as_dict() or not value:
            raise SystemExit(f"--point takes NAME=V,NAME=V with NAME a CPG parameter ({', '.join(BASELINE.as_dict())})")
        point[name] = float(value)
    return point


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--point", action="append", required=True, type=_point)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--duration", type=float, default=30.0)
    args = ap.parse_args()
    rows = []
    for point in args.point:
        rate = run_rate(baseline_controller(BASELINE.replace(**point)), WorldConfig(), args.duration,
                        episodes=args.episodes, seed=args.seed)
        row = {**point, "walked": rate.successes, "episodes": rate.n,
               "velocity": sum(r.velocity for r in rate.results) / rate.n,
               "heading_change": [r.heading_change for r in rate.results],
               "swing_clearance": [r.swing_clearance for r in rate.results],
               "duty_factor": [r.duty_factor for r in rate.results],
               "measured_stride": [r.stride_duration for r in rate.results], "fell": [r.fell for r in rate.results]}
        rows.append(row)
        print(json.dumps(row), flush=True)
    best = max(rows, key=lambda r: (r["walked"], r["velocity"]))
    print(json.dumps({"chosen": {k: best[k] for k in args.point[0]}, "walked": best["walked"],
                      "velocity": best["velocity"]}))


if __name__ == "__main__":
    main()

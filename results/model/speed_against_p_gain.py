"""The factory gait's speed over its step geometry at servo P gains 32 (the MX-28 default), 64 and 128.

    python results/model/speed_against_p_gain.py [--episodes 10] [--x-move 10] > results/model/speed_against_p_gain_<commit>.md

The same randomised 30 s worlds as `symgait bench model` (seed 2000): if the 13 % over the geometry at 10 mm
steps were the contact (slip), a stiffer servo would not remove it; if it is the stance leg giving under load
(the P law's static error changes sign as the body passes over the foot), it shrinks with the gain.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from symgait.capabilities import step_geometry_speed
from symgait.runs import EVALUATION_SEED
from symgait.sim import CURRENT_MODEL, WorldConfig
from symgait.sim._actuator import MX28Params
from symgait.walking import RobotisController, RobotisParams, run_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--x-move", type=float, default=10.0, help="forward step (mm)")
    parser.add_argument("--gains", type=float, nargs="+", default=[32.0, 64.0, 128.0])
    args = parser.parse_args()
    params = RobotisParams().with_values({"x_move": args.x_move})
    geometry = step_geometry_speed(params)
    print(f"Factory gait, {args.x_move:g} mm steps, {args.episodes} randomised 30 s worlds of seed {EVALUATION_SEED}, "
          f"model {CURRENT_MODEL}; geometry {geometry:.4f} m/s.\n")
    print("| P gain | up | mean velocity (m/s) | speed / geometry | median swing clearance (mm) |")
    print("|---|---|---|---|---|")
    for gain in args.gains:
        config = WorldConfig(mx28=replace(MX28Params(), p_gain=gain))
        rate = run_rate(RobotisController(params), config, 30.0, episodes=args.episodes, seed=EVALUATION_SEED,
                        condition=0)
        up = [r for r in rate.results if not r.fell and r.invalid is None]
        velocity = float(np.mean([r.velocity for r in up])) if up else float("nan")
        clearance = rate.median("swing_clearance")
        print(f"| {gain:g} | {len(up)} of {rate.n} | {velocity:.4f} | {velocity / geometry:.0%} | "
              f"{'-' if clearance is None else f'{clearance * 1000:.1f}'} |")


if __name__ == "__main__":
    main()

"""Re-tune the hand-tuned CPG's parameters on the MX-28 motor model (symgait.walking.BASELINE).

The CPG of the velocity-servo model falls on the motor model within 4 s (its posture sags on the
compliant P-only servos and it leans back 0.1 rad). This script runs CMA-ES (pycma) on the seven
shape parameters, the stride duration fixed at 1.543 s, from START (the old values with a deeper
crouch, a forward lean like the ROBOTIS walking module's hip-pitch offset and less sway: found by a
coarse grid on the nominal world, the best point of which stayed up for 11.5 s), scoring each candidate
on TRAIN_SEEDS randomised 12 s flat-ground episodes (the same worlds for every candidate):
score = distance - (fell ? 1 + (1 - fall_time / 12) : 0), mean over the worlds.

    python results/cpg_tuning/tune_cpg.py 7 1        # stage 1: 7 iterations from START1
    python results/cpg_tuning/tune_cpg.py 7 2        # stage 2: from stage 1's best, 5 workers
    python results/cpg_tuning/tune_cpg.py 1 3        # stage 3: from stage 2's best, four 30 s worlds
    python results/cpg_tuning/tune_cpg.py 30 4       # stage 4: from a grid point (START4), as stage 3

Stage 1 (tuning_stage1.json) ran 7 iterations from START1 on 2 workers and was stopped to restart on
more workers (the machine was shared); stage 2 (tuning_stage2.json) started from its best candidate
and ran 7 iterations; its best walked 12 s but fell in 6 of 10 randomised 30 s episodes, so stage 3
(tuning.json) scores four 30 s worlds.
Seeds: CMA-ES seed 1, worlds episode_seed(7, 0, k) for k < 3.
"""

from __future__ import annotations

import json
import sys
from multiprocessing import Pool
from pathlib import Path

import cma
import numpy as np

from symgait.walking import BASELINE, baseline_controller
from symgait.sim import WorldConfig, episode_seed, run_episode

NAMES = ("crouch", "lean", "balance", "flexion", "flexion_phase", "compass", "compass_phase")
SCALE = np.array([0.1, 0.05, 0.05, 0.05, 0.3, 0.05, 0.3])   # a sensible step per parameter
TRAIN_SEEDS = [episode_seed(7, 0, k) for k in range(3)]
DURATION = 12.0
# Stage 3: the 12 s worlds do not see the falls that come later (stage 2's best fell in 6 of 10 30 s
# episodes): four 30 s worlds.
STAGE3_SEEDS = [episode_seed(7, 1, k) for k in range(4)]
STAGE3_DURATION = 30.0


def params_of(x):
    return BASELINE.replace(**{n: float(v) for n, v in zip(NAMES, x)})


def score(x, seeds=None, duration=None) -> float:
    params = params_of(x)
    seeds, duration = seeds or TRAIN_SEEDS, duration or DURATION
    total = 0.0
    for seed in seeds:
        r = run_episode(baseline_controller(params), WorldConfig(), duration, record=False, seed=seed)
        s = -5.0 if r.invalid else r.distance - (1 + (1 - r.fall_time / duration) if r.fell else 0.0)
        total += s
    return total / len(seeds)


def score3(x) -> float:
    return score(x, STAGE3_SEEDS, STAGE3_DURATION)


START1 = BASELINE.replace(crouch=0.45, lean=0.25, balance=0.09)
# The best candidate of stage 1 (its iteration 5: 0.175 m in 12 s, no fall in its three worlds).
START2 = BASELINE.replace(crouch=0.49005161965797833, lean=0.3029856507276367, balance=0.12401291665113319,
                          flexion=0.09527216410978137, flexion_phase=1.4352017884027721,
                          compass=0.11958864398598085, compass_phase=1.5026671139305783)


# The best candidate of stage 2 (0.280 m in 12 s).
START3 = BASELINE.replace(crouch=0.4795919015442892, lean=0.2952841989052868, balance=0.11532843838350103,
                          flexion=0.10225360235740828, flexion_phase=1.2764756624713107,
                          compass=0.12879045886168763, compass_phase=1.7023979527782112)


# Stage 3 scored 0.41 at its first iteration; its start never lifts a foot (a shuffle) and every
# candidate near it has under 0.13 rad of knee flexion. A 16-point grid around it on the nominal world
# (flexion 0.3/0.5, balance 0.12/0.18, compass 0.13/0.2, flexion phase 1.3/1.75; 15 s) found this point,
# 0.67 m in 15 s without a fall, and walked 7 of 10 randomised 30 s episodes at 0.03-0.06 m/s: stage 4
# starts there.
START4 = START3.replace(crouch=0.48, lean=0.3, balance=0.18, flexion=0.3, flexion_phase=1.75, compass=0.2,
                        compass_phase=1.70)


def main(iterations: int = 30, stage: int = 4) -> None:
    start, workers, sigma, popsize = {1: (START1, 2, 0.5, 10), 2: (START2, 5, 0.4, 10), 3: (START3, 4, 0.3, 8),
                                      4: (START4, 4, 0.3, 8)}[stage]
    x0 = np.array([getattr(start, n) for n in NAMES])
    es = cma.CMAEvolutionStrategy(x0 / SCALE, sigma, {"seed": 1, "popsize": popsize, "verbose": -9})
    out = Path(__file__).with_name({1: "tuning_stage1.json", 2: "tuning_stage2.json", 3: "tuning_stage3.json",
                                    4: "tuning.json"}[stage])
    fitness = score3 if stage >= 3 else score
    history = []
    with Pool(workers) as pool:
        for it in range(iterations):
            xs = es.ask()
            fs = pool.map(fitness, [np.asarray(x) * SCALE for x in xs])
            es.tell(xs, [-f for f in fs])
            best = int(np.argmax(fs))
            history.append({"iteration": it, "best": fs[best], "mean": float(np.mean(fs)),
                            "params": dict(zip(NAMES, (np.asarray(xs[best]) * SCALE).tolist()))})
            print(it, round(fs[best], 3), round(float(np.mean(fs)), 3), flush=True)
            xbest = np.asarray(es.result.xbest) * SCALE
            out.write_text(json.dumps({"train_seeds": TRAIN_SEEDS, "duration": DURATION,
                                       "best_params": dict(zip(NAMES, xbest.tolist())),
                                       "best_score": -float(es.result.fbest), "history": history},
                                      indent=1) + "\n")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30, int(sys.argv[2]) if len(sys.argv) > 2 else 4)

"""Tables of rates from `symgait simulate --episodes N --json` files (results/slopes/ and results/pushes/ READMEs).

    python results/slopes/summarise.py DIR [--csv OUT] [--plot PNG]

DIR holds files named CONTROLLER_CONDITION.json (e.g. cpg_slope-10.json, cpg_course.json, cpg_slopes-10:10.json
(slopes drawn per episode), cpg_5N_from-front.json).
Prints one markdown row per controller, one column per condition: walked of episodes (criterion) with the 95 %
Wilson interval, falls and the mean velocity (m/s), then the checks the other episodes failed; --csv writes the
same in long form, --plot a PNG of velocity against slope with the slopes each controller walks.
"""

import csv
import json
import re
import sys
from pathlib import Path


def _condition_key(condition):
    slope = re.fullmatch(r"slope(-?\d+(?:\.\d+)?)", condition)
    if slope:
        return (0, float(slope.group(1)), "")
    push = re.fullmatch(r"(\d+(?:\.\d+)?)N_(.+)", condition)
    if push:
        return (2, float(push.group(1)), push.group(2))
    return (1, 0.0, condition)


def load(directory):
    cells = {}
    for path in sorted(Path(directory).glob("*.json")):
        if path.stat().st_size == 0:  # still being written
            continue
        controller, condition = path.stem, ""
        # controller names may hold underscores: the condition is the last part that parses as one
        parts = path.stem.split("_")
        for i in range(1, len(parts)):
            head, tail = "_".join(parts[:i]), "_".join(parts[i:])
            if re.fullmatch(r"slope-?\d+(?:\.\d+)?|slopes-?\d+:-?\d+|course|\d+(?:\.\d+)?N_.+", tail):
                controller, condition = head, tail
                break
        cells[controller, condition] = json.loads(path.read_text(encoding="utf-8"))
    return cells


def cell_text(claim):
    low, high = claim["success_interval"]
    falls = sum(1 for e in claim["per_episode"] if e["fell"])
    return f"{claim['walked']}/{claim['episodes']} [{low:.2f}, {high:.2f}] f{falls} {claim['mean_velocity']:.3f}"


def main(argv):
    directory = argv[0]
    cells = load(directory)
    controllers = list(dict.fromkeys(c for c, _ in cells))
    conditions = sorted({k for _, k in cells}, key=_condition_key)
    print("| controller | " + " | ".join(conditions) + " |")
    print("|---|" + "---|" * len(conditions))
    for controller in controllers:
        row = [cell_text(cells[controller, k]) if (controller, k) in cells else "-" for k in conditions]
        print(f"| {controller} | " + " | ".join(row) + " |")
    print()
    print("Failed checks (episodes that did not walk, by the first check each failed):")
    print()
    for controller in controllers:
        failed = [f"{k} ({', '.join(f'{name} {n}' for name, n in sorted(cells[controller, k]['failed_checks'].items()))})"
                  for k in conditions if (controller, k) in cells and cells[controller, k]["failed_checks"]]
        print(f"- {controller}: {'; '.join(failed) if failed else 'none'}")
    if "--csv" in argv:
        out = argv[argv.index("--csv") + 1]
        with open(out, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["controller", "condition", "episodes", "walked", "wilson_low", "wilson_high", "falls",
                             "mean_velocity", "median_swing_clearance", "median_duty_factor",
                             "median_stride_duration", "model", "failed_checks"])
            for (controller, condition), claim in sorted(cells.items(), key=lambda kv: (
                    controllers.index(kv[0][0]), _condition_key(kv[0][1]))):
                falls = sum(1 for e in claim["per_episode"] if e["fell"])
                writer.writerow([controller, condition, claim["episodes"], claim["walked"], *claim["success_interval"],
                                 falls, claim["mean_velocity"], claim["median_swing_clearance"],
                                 claim["median_duty_factor"], claim["median_stride_duration"], claim["model"],
                                 json.dumps(claim["failed_checks"], sort_keys=True)])


    if "--plot" in argv:
        plot(cells, controllers, argv[argv.index("--plot") + 1])


def plot(cells, controllers, path):
    """Velocity against slope, and per controller the slopes it walks (>= 80 % of the worlds)."""
    import pandas as pd
    from symgait.plots import plot_slope_sweep

    rows = [{"controller": controller, "slope": float(condition.removeprefix("slope")),
             "velocity": claim["mean_velocity"], "walked": bool(claim["walks"])}
            for (controller, condition), claim in cells.items() if re.fullmatch(r"slope-?\d+(?:\.\d+)?", condition)]
    table = pd.DataFrame(rows)
    table["controller"] = pd.Categorical(table["controller"], categories=controllers, ordered=True)
    plot_slope_sweep(table.sort_values(["controller", "slope"]).astype({"controller": str}), path)


if __name__ == "__main__":
    main(sys.argv[1:])

"""One markdown table row per claim file of `symgait simulate --episodes N --json` (results/main_command/README.md).

    python results/main_command/summarise.py LABEL=path/claim.json [LABEL=path ...]   (the last "=" splits)
"""

import json
import sys


def _range(values, fmt):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    low, high = min(values), max(values)
    return fmt.format(low) if fmt.format(low) == fmt.format(high) else f"{fmt.format(low)}-{fmt.format(high)}"


def row(label, claim):
    episodes = claim["per_episode"]
    low, high = claim["success_interval"]
    failed = ", ".join(f"{k} {v}" for k, v in sorted(claim["failed_checks"].items())) or "-"
    falls = sum(1 for e in episodes if e["fell"])
    return (f"| {label} | {claim['walked']} of {claim['episodes']} [{low:.2f}, {high:.2f}] | {falls} | "
            f"{claim['mean_velocity']:.4f} | {_range([e['swing_clearance'] and e['swing_clearance'] * 1000 for e in episodes], '{:.1f}')} | "
            f"{_range([e['duty_factor'] for e in episodes], '{:.2f}')} | "
            f"{_range([e['stride_duration'] for e in episodes], '{:.3f}')} | "
            f"{_range([abs(e['heading_change']) for e in episodes], '{:.2f}')} | {failed} |")


if __name__ == "__main__":
    print("| controller | walk (criterion), 95 % Wilson | falls | mean velocity (m/s) | swing clearance (mm) | duty factor "
          "| stride (s) | \\|heading change\\| (rad) | failed checks |")
    print("|---|---|---|---|---|---|---|---|---|")
    for item in sys.argv[1:]:
        label, _, path = item.rpartition("=")
        print(row(label, json.load(open(path, encoding="utf-8"))))

#!/bin/bash
# What a gait's feedback does: every feedback input its best formula reads is held at its mean over
# one held-out episode (t > 3 s, the left leg's view), and the gait is scored again on the 10 held-out
# worlds of seed 100. Prints one JSON line per run (the inputs fixed, and the walking rate with and without).
# usage (from the repository root): bash results/main_command/fixed_inputs.sh RUN [RUN ...]
set -euo pipefail
tmp=$(mktemp -d)
for run in "$@"; do
  symgait simulate --controller "$run" --duration 30 --seed 100 --out "$tmp/ts" --json > /dev/null
  fix=$(python - "$run" "$tmp/ts/timeseries.csv" <<'PY'
import sys
import pandas as pd
from symgait.evolution import load_run, ranked_entries
from symgait.evolution._results import sensors_read
from symgait.walking import FEEDBACK_SOURCES  # input -> (left leg's sensor column, right leg's, sign)
series = pd.read_csv(sys.argv[2])
series = series[series.t > 3]
used = sensors_read(ranked_entries(load_run(sys.argv[1]))[0].genome)
print(" ".join(f"--fix-input {u}={series[FEEDBACK_SOURCES[u][0]].mean():.4f}" for u in used.split(",") if u != "-"))
PY
)
  with=$(symgait simulate --controller "$run" --episodes 10 --duration 30 --seed 100 --json --out "$tmp/a")
  # shellcheck disable=SC2086  # $fix is a list of options
  without=$(symgait simulate --controller "$run" $fix --episodes 10 --duration 30 --seed 100 --json --out "$tmp/b")
  python - "$run" "$fix" "$with" "$without" <<'PY'
import json, sys
run, fix, with_, without = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), json.loads(sys.argv[4])
print(json.dumps({"run": run, "fixed": fix, "with_sensors": [with_["walked"], round(with_["mean_velocity"], 4)],
                  "inputs_fixed": [without["walked"], round(without["mean_velocity"], 4)]}))
PY
done
rm -rf "$tmp"

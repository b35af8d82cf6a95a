"""The controller benchmark runs and reports its four figures (never asserts on wall-clock time)."""

from __future__ import annotations

import math

from symgait.export import render_c
from symgait.export.bench import bench_controller, bench_spec, node_count
from symgait.serialize import gait_to_dict


def test_bench_spec_is_deterministic_with_60_nodes():
    spec = bench_spec()
    assert sum(node_count(spec.formula(d)) for d in spec.formulas) == 60
    assert gait_to_dict(spec) == gait_to_dict(bench_spec())
    assert spec.uses_feedback
    render_c(spec)  # printable in both languages


def test_bench_controller_reports_all_implementations():
    result = bench_controller(ticks=50, c_loop_ticks=5000, repeats=1)
    for key in ("lambdify_us", "python_us", "c_loop_us", "c_ctypes_us"):
        assert math.isfinite(result[key]) and result[key] > 0.0, (key, result)
    assert result["nodes"] == 60

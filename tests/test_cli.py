"""The command line as a user runs it: simulate and bench outputs, and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

JSON_KEYS = {"distance", "velocity", "lateral_drift", "fell", "fall_time", "invalid", "stride_duration",
             "stride_length", "cost_of_transport"}


def symgait(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "symgait.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def test_simulate_json_has_the_documented_keys():
    proc = symgait("simulate", "--controller", "baseline", "--duration", "3", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert JSON_KEYS <= set(data)
    assert data["fell"] is False and data["invalid"] is None and data["fall_time"] is None


def test_simulate_writes_csv_and_plot(tmp_path):
    proc = symgait("simulate", "--duration", "2", "--slope", "-4", "--out", tmp_path, "--plot")
    assert proc.returncode == 0, proc.stderr
    assert "forward distance" in proc.stdout
    assert (tmp_path / "timeseries.csv").stat().st_size > 1000
    assert (tmp_path / "functional.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["simulate", "--controller", "nosuch"], "unknown controller"),
    (["simulate", "--duration", "-2"], "--duration"),
    (["simulate", "--slope", "31"], "--slope"),
    (["simulate", "--slope", "x"], "--slope"),
    (["simulate", "--course", "moon"], "unknown course"),
    (["simulate", "--wrong-flag"], "No such option"),
    (["export", "--lang", "fortran", "baseline"], "--lang"),
    (["export", "--lang", "c", "/no/such/run"], "unknown controller"),
    (["nosuchcommand"], "No such command"),
])
def test_bad_arguments_give_one_line_and_exit_2(args, message):
    proc = symgait(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert message in lines[0]


def test_bench_sim_json_keys():
    proc = symgait("bench", "sim", "--steps", "300", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert {"bare_step_us", "episode_step_us", "ratio", "realtime_factor"} <= set(data)
    assert data["ratio"] > 0 and data["bare_step_us"] > 0


def test_export_genome_with_unknown_operator_is_rejected(tmp_path):
    genome = {"format": "symgait-genome/1", "formulas": {d: ["exec", "phi"] for d in
              ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")}}
    path = tmp_path / "hostile.json"
    path.write_text(json.dumps(genome))
    proc = symgait("export", "--lang", "python", path, "--out", tmp_path / "out")
    assert proc.returncode == 2 and "unknown operator" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_replay_writes_an_animation(tmp_path):
    gif = tmp_path / "walk.gif"
    proc = symgait("replay", "baseline", "--out", gif, "--duration", "1.5", "--fps", "5")
    assert proc.returncode == 0, proc.stderr
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    html = tmp_path / "walk.html"
    proc = symgait("replay", "baseline", "--out", html, "--duration", "1", "--fps", "4")
    assert proc.returncode == 0, proc.stderr
    assert "<script" in html.read_text()
    bad = symgait("replay", "baseline", "--out", tmp_path / "walk.mp4")
    assert bad.returncode == 2 and ".gif or .html" in bad.stderr


@pytest.mark.parametrize("lang, suffix", [("c", ".c"), ("python", ".py")])
def test_simulate_runs_an_exported_controller_like_the_formula(lang, suffix, tmp_path):
    out = tmp_path / lang
    assert symgait("export", "--lang", lang, "baseline", "--out", out).returncode == 0
    code = next(p for p in out.iterdir() if p.suffix == suffix and p.name != "main.c")
    exported = symgait("simulate", "--controller", code, "--duration", "2", "--json", "--out", tmp_path / "a")
    formula = symgait("simulate", "--controller", "baseline", "--duration", "2", "--json", "--out", tmp_path / "b")
    assert exported.returncode == 0, exported.stderr
    assert json.loads(exported.stdout) == json.loads(formula.stdout)


def test_hand_tuned_gaits_resolve_by_name():
    from symgait.resolve import ResolveError, resolve_gait

    spec, label = resolve_gait("cpg-short-fb")
    assert label == "cpg-short-fb" and spec.uses_feedback
    assert not resolve_gait("cpg-short")[0].uses_feedback
    with pytest.raises(ResolveError, match="baseline, cpg-short, cpg-short-fb"):
        resolve_gait("cpg-long")

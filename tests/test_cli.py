"""The command line as a user runs it: simulate and bench outputs, one-line errors with exit code 2,
and the edges of issue 13: checks made before any simulation, slug export directories, --name, and
where the study writes."""

import json
import os
import subprocess
import sys
from pathlib import Path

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
    assert data["model"] == "mx28-motor/4"
    old = symgait("simulate", "--model", "mx28-v3", "--duration", "1", "--json")
    assert old.returncode == 0, old.stderr
    assert json.loads(old.stdout)["model"] == "mx28-motor/3"


def test_simulate_writes_csv_and_plot(tmp_path):
    proc = symgait("simulate", "--duration", "2", "--slope", "-4", "--out", tmp_path, "--plot")
    assert proc.returncode == 0, proc.stderr
    assert "forward distance" in proc.stdout and "(mx28-motor/4)" in proc.stdout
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
    (["simulate", "--controller", "cpg-short-fb", "--fix-input", "pitch"], "--fix-input takes INPUT=VALUE"),
    (["simulate", "--controller", "cpg-short-fb", "--fix-input", "heading=0"], "unknown feedback input(s) heading"),
    (["simulate", "--controller", "cpg-short-fb", "--fix-input", "pitch=nan"], "needs a finite value: pitch"),
    (["simulate", "--controller", "gait.py", "--fix-input", "pitch=0"], "only in formulas, not in exported code"),
])
def test_bad_arguments_give_one_line_and_exit_2(args, message):
    proc = symgait(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert message in lines[0]


def test_bench_sim_json_keys():
    proc = symgait("bench", "sim", "--steps", "300", "--episode-duration", "0.5", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert {"bare_step_us", "episode_step_us", "ratio", "ratio_recorded", "realtime_factor", "episodes_per_core_hour",
            "episodes_per_core_hour_reference", "fidelity_speedup"} <= set(data)
    assert data["episode_duration"] == 0.5 and data["episodes_per_core_hour_reference"] > 0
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


def test_a_fixed_input_is_the_gait_with_that_sensor_replaced_by_the_constant(tmp_path):
    from symgait.serialize import gait_to_dict
    from symgait.walking import INPUT_SYMBOLS, hand_tuned_spec

    spec = hand_tuned_spec("cpg-short-fb")
    fixed = spec.with_inputs_fixed({"pitch": 0.05})
    assert spec.uses_feedback and not fixed.uses_feedback
    pitch = next(s for s in INPUT_SYMBOLS if s.name == "pitch")
    assert fixed.formula("hip_pitch") == spec.formula("hip_pitch").subs(pitch, 0.05)
    assert fixed.formula("knee") == spec.formula("knee")
    by_hand = tmp_path / "by_hand.json"
    by_hand.write_text(json.dumps(gait_to_dict(fixed)))

    def run(*args):
        proc = symgait("simulate", "--duration", "3", "--json", "--out", tmp_path / "out", *args)
        assert proc.returncode == 0, proc.stderr
        return json.loads(proc.stdout)

    ablated = run("--controller", "cpg-short-fb", "--fix-input", "pitch=0.05")
    assert ablated.pop("fixed_inputs") == {"pitch": 0.05}
    assert ablated == run("--controller", by_hand)
    assert ablated != run("--controller", "cpg-short-fb")


def test_hand_tuned_gaits_resolve_by_name():
    from symgait.resolve import ResolveError, resolve_gait

    spec, label = resolve_gait("cpg-short-fb")
    assert label == "cpg-short-fb" and spec.uses_feedback
    assert not resolve_gait("cpg-short")[0].uses_feedback
    with pytest.raises(ResolveError, match="baseline, cpg-short, cpg-short-fb"):
        resolve_gait("cpg-long")


# ----------------------------------------------------------------------------- edges of issue 13
def symgait_in(cwd, *args, env=None, timeout=120):
    """symgait run from ``cwd`` with runs under cwd/runs (so that anything written shows there)."""
    environment = {**os.environ, "SYMGAIT_RUNS": str(Path(cwd) / "runs"), **(env or {})}
    return subprocess.run([sys.executable, "-m", "symgait.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env=environment)


# Each budget is an hour of simulation or more, so a check made after the work (or none) times out the test.
EDGES = [
    (["evolve", "--generations", "0", "--population", "2", "--quiet"], "'--generations': 0 is not in the range x>=1"),
    (["evolve", "--run-dir", "/dev/null/x", "--population", "40", "--generations", "500", "--quiet"],
     "--run-dir /dev/null/x cannot be created: /dev/null is not a directory"),
    (["simulate", "--out", "/dev/null/y", "--duration", "3600"],
     "--out directory /dev/null/y cannot be created: /dev/null is not a directory"),
    (["replay", "baseline", "--out", "/dev/null/walk.gif", "--duration", "3600"],
     "--out /dev/null/walk.gif: its directory /dev/null is a file"),
    (["simulate", "--duration", "100000"], "--duration must be a number of seconds within 0 < duration <= 3600"),
    (["replay", "baseline", "--out", "walk.gif", "--duration", "1e9"], "within 0 < duration <= 3600, got 1000000000.0"),
    (["export", "--lang", "c", "baseline", "--out", "/dev/null/z"], "--out directory /dev/null/z cannot be created"),
    (["export", "--lang", "c", "baseline", "--name", "2bad"], "--name: controller name '2bad' is not usable"),
    (["export", "--lang", "c", "baseline", "--name", "int"], "--name: controller name 'int' is not usable"),
    (["export", "--lang", "python", "baseline", "--name", "a b"], "--name: controller name 'a b' is not usable"),
    (["study", "flat", "--seeds", "1"], "is not a symgait checkout, so ./results has none of the study's runs"),
    (["study", "flat", "--results-dir", "/dev/null/r"], "--results-dir /dev/null/r cannot be created"),
]


@pytest.mark.parametrize("args, message", EDGES, ids=[" ".join(a[:3]) for a, _ in EDGES])
def test_cli_edges_fail_up_front_with_one_line_and_write_nothing(tmp_path, args, message):
    proc = symgait_in(tmp_path, *args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert proc.stdout == ""
    assert list(tmp_path.iterdir()) == []  # no run, csv or export directory


def test_simulate_checks_its_default_directory_before_the_episode(tmp_path):
    proc = symgait_in(tmp_path, "simulate", "--duration", "3600", env={"SYMGAIT_RUNS": "/dev/null/runs"})
    assert proc.returncode == 2 and "cannot be created: /dev/null is not a directory" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and list(tmp_path.iterdir()) == []


@pytest.fixture
def checkout_copy(tmp_path):
    """A project root (SYMGAIT_ROOT) whose generated/ is temporary: models/ and templates/ linked in."""
    from symgait.paths import project_root

    root = tmp_path / "root"
    root.mkdir()
    for name in ("models", "templates"):
        (root / name).symlink_to(project_root() / name)
    return root


@pytest.mark.parametrize("lang, files", [("c", ["baseline_cpg.h", "baseline_cpg.c", "main.c", "gait.json"]),
                                         ("python", ["baseline_cpg.py", "gait.json"])])
def test_export_directory_is_a_slug_and_the_name_derives_from_it(checkout_copy, tmp_path, lang, files):
    proc = symgait_in(tmp_path, "export", "--lang", lang, "baseline", env={"SYMGAIT_ROOT": str(checkout_copy)})
    assert proc.returncode == 0, proc.stderr
    out = checkout_copy / "generated" / "baseline-cpg" / lang  # the gait's label is 'baseline CPG'
    assert proc.stdout.split() == [str(out / f) for f in files]
    assert sorted(p.name for p in (checkout_copy / "generated").iterdir()) == ["baseline-cpg"]


def _export_c(tmp_path, what, out, *name):
    proc = symgait_in(tmp_path, "export", "--lang", "c", what, "--out", out, *name)
    assert proc.returncode == 0, proc.stderr
    return [Path(line) for line in proc.stdout.split()]


def _link(tmp_path, first, second, exe):
    """Compile a program calling both controllers; (compiler result, program output or None)."""
    from symgait.export import C_FLAGS, find_compiler

    names = [p.stem for p in (first[1], second[1])]
    program = tmp_path / f"{exe}.c"
    program.write_text("#include <stdio.h>\n" + "".join(f'#include "{n}.h"\n' for n in names) + """
int main(void)
{
    double sensors[64] = {0.0}, a[20], b[20];
""" + f"""    {names[0]}_state sa;
    {names[1]}_state sb;
    {names[0]}_reset(&sa);
    {names[1]}_reset(&sb);
    {names[0]}_step(&sa, 2.0, sensors, a);
    {names[1]}_step(&sb, 2.0, sensors, b);
    printf("%.17g %.17g\\n", a[12], b[12]);
    return 0;
}}
""")
    command = [*find_compiler(), *C_FLAGS, "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{first[1].parent}",
               f"-I{second[1].parent}", "-o", str(tmp_path / exe), str(program), str(first[1]), str(second[1]), "-lm"]
    built = subprocess.run(command, capture_output=True, text=True)
    if built.returncode != 0:
        return built, None
    return built, subprocess.run([str(tmp_path / exe)], capture_output=True, text=True, check=True).stdout


def test_two_exports_link_into_one_c_program(tmp_path):
    from symgait.walking import FormulaController, hand_tuned_spec
    from symgait.sim import neutral_observation

    left = _export_c(tmp_path, "baseline", tmp_path / "a", "--name", "left_cpg")
    right = _export_c(tmp_path, "cpg-short", tmp_path / "b")  # default name from the slug: cpg_short
    assert [p.name for p in left[:2]] == ["left_cpg.h", "left_cpg.c"]
    assert [p.name for p in right[:2]] == ["cpg_short.h", "cpg_short.c"]
    built, out = _link(tmp_path, left, right, "both")
    assert built.returncode == 0, built.stderr
    zeros = neutral_observation() * 0.0
    expected = [FormulaController(hand_tuned_spec(n)).step(2.0, zeros)[12] for n in ("baseline", "cpg-short")]
    assert [float(v) for v in out.split()] == expected
    # the control: two exports of the same name do clash, so the link above is what --name bought
    same_a = _export_c(tmp_path, "baseline", tmp_path / "c", "--name", "controller")
    same_b = _export_c(tmp_path, "cpg-short", tmp_path / "d", "--name", "controller")
    clash, _ = _link(tmp_path, same_a, same_b, "clash")
    assert clash.returncode != 0 and "controller_step" in clash.stderr


def test_study_says_where_it_writes(tmp_path):
    results = tmp_path / "elsewhere"
    proc = subprocess.Popen([sys.executable, "-m", "symgait.cli", "study", "flat", "--results-dir", str(results),
                             "--seeds", "1", "--population", "2", "--generations", "1", "--episode", "0.5",
                             "--evaluation", "0.5", "--workers", "0", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, cwd=tmp_path,
                            env={**os.environ, "SYMGAIT_RUNS": str(tmp_path / "runs")})
    try:
        first = proc.stdout.readline()
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
    assert first == f"results directory: {results.resolve()} (evolution runs in {results.resolve() / 'runs'})\n"


def test_simulate_says_why_an_episode_without_a_fall_did_not_count(capsys):
    # An episode can end valid-less without a fall (the robot left the world, the state blew up):
    # its row must not read like a walk.
    from dataclasses import replace

    from symgait.cli._gait_commands import _simulate_rate_output
    from symgait.sim import WorldConfig, run_episode
    from symgait.sim.bench import StandingController
    from symgait.walking import EpisodeRate

    result = run_episode(StandingController(), WorldConfig(), 0.5, record=False, seed=3)
    # the metrics of a gait that walks by the criterion, hand-made on a standing episode
    walking = replace(result, velocity=0.1, distance=1.0, step_count=20, swing_clearance=0.02, duty_factor=0.6,
                      alternation=1.0, heading_change=0.0, heading_drift=0.0)
    left = replace(walking, invalid="robot left the world (torso at x=2.97, y=2.50, z=0.33 m)")
    rate = EpisodeRate(results=(walking, left), seeds=(3, 4))
    _simulate_rate_output(rate, "gait", WorldConfig(), [], False, {})
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  seed")]
    assert rows[0].endswith("no fall; walks") and "not counted: robot left the world" in rows[1]
    assert rate.successes == 1

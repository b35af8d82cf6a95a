"""Choosing a run's gait on validation worlds (`symgait validate`): a real tiny run, real DART episodes."""

import json
import shutil
import subprocess
import sys

import pytest
import sympy

from symgait.evolution import (VALIDATION_FILE, EvaluatorOptions, choose_rank, gait_from_run, load_run,
                               settings_from_preset, start_run, validate_run, validation_row)
from symgait.gp import Genome
from symgait.runs import CHECKPOINT_FILE, VALIDATION_SEED, RunError
from symgait.serialize import expr_to_tree
from symgait.sim import WorldConfig
from symgait.walking import INPUT_SYMBOLS, baseline_spec, genome_from_gait


def symgait(*args):
    return subprocess.run([sys.executable, "-m", "symgait.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A real run on the CPG's posture and stride (seeded with it), so that its genome is the CPG."""
    run = tmp_path_factory.mktemp("validate") / "run"
    start_run(settings_from_preset("quick", generations=2, population=6, duration=1.0, seed=3,
                                   seed_with_baseline=True), run, options=EvaluatorOptions(workers=0))
    return run


@pytest.fixture(scope="module")
def known_run(tiny_run, tmp_path_factory):
    """tiny_run with a hall of fame whose right choice is known: rank 1 (the fitter in training) barely moves
    (each joint 0.001 rad per harmonic: it neither falls nor walks), rank 2 is the hand-tuned CPG, which walks."""
    run = tmp_path_factory.mktemp("known") / "run"
    shutil.copytree(tiny_run, run)
    (run / VALIDATION_FILE).unlink(missing_ok=True)
    task = load_run(run).settings.task
    phi = INPUT_SYMBOLS[0]  # the phase
    still = sum(sympy.Float(0.001) * sympy.sin(k * phi) for k in range(1, 7))

    def entry(formulas, fitness):
        genome = Genome.from_formulas(formulas, task.evolved_dofs)
        return {"genome": dict(zip(genome.slots, map(expr_to_tree, genome.exprs))), "fitness": fitness,
                "complexity": genome.complexity, "generation": 0, "metrics": {}}

    # the still gait is the more complex: a simpler, fitter entry would drop the CPG from the hall of fame
    state = json.loads((run / CHECKPOINT_FILE).read_text())
    state["hall_of_fame"] = [entry(dict.fromkeys(task.evolved_dofs, still), 1.0),
                             entry(genome_from_gait(task, baseline_spec()), 0.5)]
    (run / CHECKPOINT_FILE).write_text(json.dumps(state))
    return run


def _row(rank, walked, velocity, n=10):
    return {"rank": rank, "walked": walked, "episodes": n, "walks": walked >= 0.8 * n, "mean_velocity": velocity}


def test_the_rank_that_walks_is_chosen_over_a_faster_one_that_does_not():
    assert choose_rank([_row(1, 4, 0.12), _row(2, 10, 0.05)]) == 2
    assert choose_rank([_row(1, 8, 0.12), _row(2, 10, 0.05)]) == 2    # both walk: the one that walks more
    assert choose_rank([_row(1, 10, 0.05), _row(2, 10, 0.09)]) == 2   # equal worlds: the faster
    assert choose_rank([_row(1, 10, 0.05), _row(2, 10, 0.05)]) == 1   # equal: the fitter in training
    assert choose_rank([_row(1, 0, None), _row(2, 0, 0.0)]) == 2
    with pytest.raises(ValueError):
        choose_rank([])


def test_every_entry_is_scored_on_the_validation_worlds_and_the_one_that_walks_is_chosen(known_run):
    """On mx28-motor/2 neither entry steps (the hand-tuned CPG shuffles, soles up 0-4 mm): the rule then
    takes the one that walks most worlds (none here) and is fastest, the CPG, over the training's first."""
    result = validate_run(known_run, WorldConfig(), episodes=2, duration=5.0, seed=VALIDATION_SEED)
    assert [(r["rank"], r["fitness"]) for r in result.rows] == [(1, 1.0), (2, 0.5)]
    still, cpg = result.rows
    assert (still["walked"], still["falls"], still["walks"]) == (0, 0, False)
    assert abs(still["mean_velocity"]) < 0.002  # it stands: a gait's velocity is measured, not made up
    assert (cpg["walked"], cpg["falls"], cpg["walks"]) == (0, 0, False) and cpg["mean_velocity"] > 0.01
    assert cpg["failed_checks"] and still["failed_checks"]   # why neither walks, by the criterion
    assert result.chosen == 2  # the CPG, over the entry that ranks first in training
    saved = json.loads((known_run / VALIDATION_FILE).read_text())
    assert saved["chosen_rank"] == 2 and saved["seed"] == VALIDATION_SEED and saved["rows"] == result.rows


def test_the_runs_own_seed_and_bad_arguments_are_refused_with_the_fix(tiny_run):
    with pytest.raises(RunError, match="the run's own seed"):
        validate_run(tiny_run, WorldConfig(), episodes=1, duration=1.0, seed=3)
    with pytest.raises(RunError, match="--episodes"):
        validate_run(tiny_run, WorldConfig(), episodes=0, duration=1.0, seed=VALIDATION_SEED)


def test_the_command_prints_the_choice_and_refuses_what_is_not_a_run(known_run, tiny_run, tmp_path):
    proc = symgait("validate", known_run, "--episodes", "1", "--duration", "5", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["chosen_rank"] == 2 and data["episodes"] == 1 and data["seed"] == VALIDATION_SEED
    proc = symgait("validate", known_run, "--episodes", "1", "--duration", "5")
    assert proc.returncode == 0, proc.stderr
    chosen = [line for line in proc.stdout.splitlines() if "<- chosen" in line]
    assert len(chosen) == 1 and chosen[0].split()[0] == "2" and "--rank validated" in proc.stdout
    for args in [(tmp_path / "nothing",), (tiny_run, "--seed", "3"), (tiny_run, "--duration", "-1")]:
        proc = symgait("validate", *args)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr


def test_rank_validated_is_the_chosen_rank_until_the_hall_of_fame_changes(tiny_run, tmp_path):
    from symgait.resolve import ResolveError, resolve_gait

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    (run / VALIDATION_FILE).unlink(missing_ok=True)
    with pytest.raises(ResolveError, match="symgait validate"):
        resolve_gait(str(run), rank="validated")
    result = validate_run(run, WorldConfig(), episodes=1, duration=1.0, seed=VALIDATION_SEED)
    spec, label = resolve_gait(str(run), rank="validated")
    assert label.endswith(f"_rank{result.chosen}")
    assert dict(spec.formulas) == dict(gait_from_run(run, rank=result.chosen)[0].formulas)
    saved = json.loads((run / VALIDATION_FILE).read_text())
    last = len(saved["rows"])
    assert last > 1
    (run / VALIDATION_FILE).write_text(json.dumps({**saved, "chosen_rank": last}))
    assert resolve_gait(str(run), rank="validated")[1].endswith(f"_rank{last}")
    # a validation of another hall of fame (a run resumed since) must be made again, not used
    saved["rows"][0]["fitness"] += 1.0
    (run / VALIDATION_FILE).write_text(json.dumps(saved))
    with pytest.raises(ResolveError, match="another hall of fame"):
        resolve_gait(str(run), rank="validated")
    (run / VALIDATION_FILE).write_text("{not json")
    with pytest.raises(ResolveError, match="corrupt"):
        resolve_gait(str(run), rank="validated")
    with pytest.raises(ResolveError, match="needs a run"):
        resolve_gait("baseline", rank="validated")


def test_the_commands_take_rank_validated_and_refuse_bad_ranks(tiny_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    assert symgait("validate", run, "--episodes", "1", "--duration", "1").returncode == 0
    chosen = json.loads((run / VALIDATION_FILE).read_text())["chosen_rank"]
    proc = symgait("simulate", "--controller", run, "--rank", "validated", "--duration", "1",
                   "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert f"run_rank{chosen} on flat ground" in proc.stdout
    for args in [("--controller", run, "--rank", "0"), ("--controller", run, "--rank", "first"),
                 ("--controller", "baseline", "--rank", "validated"), ("--controller", "baseline", "--rank", "2")]:
        proc = symgait("simulate", *args, "--duration", "1")
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr


def test_an_exported_gait_of_a_validated_run_states_the_runs_world_and_validation(tiny_run, tmp_path):
    result = validate_run(tiny_run, WorldConfig(), episodes=1, duration=1.0, seed=1000)
    proc = symgait("export", "--lang", "c", tiny_run, "--rank", "validated", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    header = next(tmp_path.glob("*.h")).read_text()
    header = " ".join(header[:header.index("*/")].replace(" * ", " ").split())
    world = load_run(tiny_run).settings.task.world_configs()[0]
    row = result.rows[result.chosen - 1]
    assert f"simulation model {world.model_version} (run {tiny_run.name}, its world configuration)" in header
    assert f"control period {world.control_period!r} s, latency {world.latency!r} s" in header
    assert (f"Validation: walked {row['walked']} of 1 randomised 1 s validation worlds (seed 1000)" in header
            and f"(rank {result.chosen})" in header)


def test_an_exported_gait_names_the_terrain_its_validation_worlds_drew(tiny_run, tmp_path):
    proc = symgait("validate", tiny_run, "--episodes", "1", "--duration", "1", "--slopes", "-10:10",
                   "--pushes", "5N", "--push-directions", "from-left")
    assert proc.returncode == 0, proc.stderr
    assert validation_row(tiny_run, 1)["terrain"] == "slopes drawn in [-10, +10] degrees, pushed by 5 N (from-left)"
    proc = symgait("export", "--lang", "python", tiny_run, "--rank", "validated", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    text = " ".join(next(tmp_path.glob("*.py")).read_text().split())
    assert "validation worlds (seed 1000, slopes drawn in [-10, +10] degrees, pushed by 5 N (from-left))" in text
    validate_run(tiny_run, WorldConfig(), episodes=1, duration=1.0, seed=1000)  # the model's own worlds again
    assert validation_row(tiny_run, 1)["terrain"] == ""

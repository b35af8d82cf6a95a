"""The study's experiments on a tiny budget: tables written, runs reused, exports identical to formulas."""

import pandas as pd
import pytest

from symgait.sim.versions import CURRENT_MODEL

from symgait.study import StudyConfig, run_export, run_flat, run_slopes


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    return StudyConfig(results_dir=tmp_path_factory.mktemp("results"), seeds=1, slope_seeds=1, population=4,
                       generations=1, episode=1.5, evaluation=2.0, workers=2)


def test_flat_table_compares_the_cpg_with_evolved_gaits(config):
    paths = run_flat(config)
    table = pd.read_csv(config.results_dir / "flat" / "flat.csv")
    assert list(table["controller"]) == ["baseline", "open-s0", "feedback-s0"]
    for column in ("velocity", "stride_length", "duty_factor", "cost_of_transport", "stride_cv"):
        assert column in table
    md = (config.results_dir / "flat" / "flat.md").read_text()
    assert "symgait study flat --seeds 1" in md
    assert all(p.exists() for p in paths)
    # a second call reuses the finished runs: the same table again
    before = (config.results_dir / "runs" / "open-s0" / "checkpoint.json").read_bytes()
    run_flat(config)
    assert (config.results_dir / "runs" / "open-s0" / "checkpoint.json").read_bytes() == before
    assert pd.read_csv(config.results_dir / "flat" / "flat.csv").equals(table)


def test_slopes_give_a_walkable_range_per_controller(config):
    run_slopes(config, kinds=("open",), slopes=(-4.0, 0.0, 4.0))
    ranges = pd.read_csv(config.results_dir / "slopes" / "walkable_range.csv")
    assert set(ranges["controller"]) == {"baseline", "cpg-short", "cpg-short-fb", "open-s0"}
    assert (config.results_dir / "slopes" / "slopes.png").is_file()


def test_exported_study_controllers_walk_like_their_formulas(config, tmp_path):
    run_export(config, generated=tmp_path / "generated")
    check = pd.read_csv(config.results_dir / "export" / "export_check.csv")
    assert len(check) >= 2 and check["identical_to_formula"].all()


def _rows(walked: dict[float, bool]) -> pd.DataFrame:
    # table rows of episodes that walk by the criterion (at their stride time of 1 s) or fell
    gait = {"invalid": None, "velocity": 0.04, "step_count": 20, "swing_clearance": 0.02, "duty_factor": 0.6,
            "alternation": 1.0, "stride_duration": 1.0, "gait_stride_duration": 1.0, "heading_change": 0.0,
            "heading_drift": 0.0, "distance": 1.0}
    return pd.DataFrame([{**gait, "slope": s, "fell": not ok} for s, ok in walked.items()])


def test_the_walkable_range_is_the_run_of_walked_slopes_around_level_ground():
    from symgait.study._experiments import _walkable_range

    assert _walkable_range(_rows({-4: True, -2: False, 0: True, 2: True, 4: False, 6: True})) == (0, 2)
    assert _walkable_range(_rows({-2: False, 0: False, 2: True, 4: True})) == (2, 4)
    assert _walkable_range(_rows({0: False, 2: False})) == (None, None)


def test_the_sweep_follows_a_walked_end_up_to_the_limit():
    from symgait.study._experiments import _beyond_ends

    assert _beyond_ends(_rows({-2: True, 0: True, 2: True}), 2.0, limit=20) == [4.0, -4.0]
    assert _beyond_ends(_rows({-2: False, 0: True, 2: True}), 2.0, limit=20) == [4.0]
    assert _beyond_ends(_rows({-2: True, 0: True, 2: True}), 2.0, limit=2) == []
    assert _beyond_ends(_rows({-2: False, 0: False, 2: False}), 2.0) == []


def test_the_slope_sweep_extends_past_an_end_the_cpg_walks(tmp_path):
    # Real episodes: the sweep goes on past every end the CPG walks and refines every boundary between a
    # walked and a fallen slope, whichever slopes this CPG walks on this model.
    from symgait.study._experiments import _walked

    config = StudyConfig(results_dir=tmp_path, seeds=1, slope_seeds=1, population=4, generations=1,
                         episode=1.5, evaluation=8.0, workers=1)
    run_slopes(config, kinds=(), slopes=(0.0, 2.0), limit=4.0)
    table = pd.read_csv(tmp_path / "slopes" / "slopes.csv")
    rows = table[table["controller"] == "baseline"]
    walked = {float(row["slope"]): bool(row["walked"]) for _, row in rows.iterrows()}
    # the CSV's verdict is the criterion's on the row's own figures
    assert all(_walked(row) == bool(row["walked"]) for _, row in rows.iterrows())
    assert {0.0, 2.0} <= set(walked) and set(walked) <= {-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0}
    for end, beyond in ((0.0, -2.0), (2.0, 4.0)):
        assert (beyond in walked) == walked[end]
    for low, high in ((-2.0, 0.0), (0.0, 2.0), (2.0, 4.0)):
        if low in walked and high in walked and walked[low] != walked[high]:
            assert (low + high) / 2 in walked
    ranges = pd.read_csv(tmp_path / "slopes" / "walkable_range.csv").set_index("controller")
    walks_from, walks_to = ranges.loc["baseline", "walks_from"], ranges.loc["baseline", "walks_to"]
    if walked[0.0]:
        assert walks_from <= 0.0 <= walks_to and walked[walks_from] and walked[walks_to]


def test_the_widest_feedback_range_is_chosen_for_export(tmp_path):
    from symgait.study._experiments import _widest_feedback_range

    config = StudyConfig(results_dir=tmp_path)
    assert _widest_feedback_range(config) is None  # no sweep yet
    (tmp_path / "slopes").mkdir()
    pd.DataFrame([{"controller": "baseline", "width_deg": 30.0}, {"controller": "rangeopen-s0", "width_deg": 25.0},
                  {"controller": "slopefb-s0", "width_deg": 15.0}, {"controller": "rangefb-s0", "width_deg": 18.0},
                  {"controller": "feedback-s1", "width_deg": None}, {"controller": "cpg-short", "width_deg": 27.0},
                  {"controller": "cpg-short-fb", "width_deg": 26.0}]).to_csv(tmp_path / "slopes" / "walkable_range.csv")
    assert _widest_feedback_range(config) == "rangefb-s0"
    # with the references, the hand-tuned feedback gait competes too (never an open-loop one)
    assert _widest_feedback_range(config, references=True) == "cpg-short-fb"


def test_a_variant_with_its_own_budget_says_so_and_names_its_seed_gait():
    from symgait.study import KINDS

    config = StudyConfig()
    assert KINDS["open"].own_budget_note("open", config) is None
    note = KINDS["shortfb"].own_budget_note("shortfb", config)
    assert "population 32, 16 generations, 30 s episodes on -16, 0, 10 degrees" in note
    assert note.endswith("seeded with cpg-short.")
    assert "seeded" not in KINDS["rangefb"].own_budget_note("rangefb", config)
    assert KINDS["growfb"].own_budget_note("growfb", config).endswith(
        "scored by the worst slope, insertion mutation weight 0.15.")
    assert KINDS["scaledfb"].own_budget_note("scaledfb", config).endswith(
        "insertion mutation weight 0.15, sensory inputs scaled to their typical magnitude.")


def test_every_variant_makes_valid_settings_and_open_loop_ones_seed_open_loop_gaits():
    from symgait.walking import hand_tuned_spec
    from symgait.study import KINDS, variant_settings

    for kind, v in KINDS.items():
        settings = variant_settings(StudyConfig(), kind, 0)
        assert settings.feedback == v.feedback, kind
        assert v.feedback or not hand_tuned_spec(v.seed_gait).uses_feedback, kind
        assert bool(settings.task.input_scales) == v.scaled_inputs, kind
    grow = variant_settings(StudyConfig(), "growfb", 1).gp
    assert dict(grow.variation)["insertion"] > 0 and "insertion" not in dict(variant_settings(
        StudyConfig(), "robustfb", 1).gp.variation)


_ARCHIVE = "results/archive/velocity-servo-0"


@pytest.mark.parametrize("results, seed_baseline", [(_ARCHIVE, True), (f"{_ARCHIVE}/scratch", False)])
def test_the_committed_runs_are_what_the_study_commands_start(results, seed_baseline):
    # the study's commands (--population 24 --generations 12 --episode 10, results/README.md) would start
    # each archived run with exactly its saved settings, so re-running them evolves the same runs
    from pathlib import Path

    from symgait.evolution import load_run
    from symgait.evolution._settings import JUMP_WEIGHT
    from symgait.runs import CHECKPOINT_FILE, is_run_dir
    from symgait.study import kind_of, variant_settings
    from symgait.walking import WALKING

    root = Path(__file__).resolve().parent.parent / results / "runs"
    config = StudyConfig(seeds=3, slope_seeds=2, population=24, generations=12, episode=10.0,
                         seed_baseline=seed_baseline)
    runs = [d for d in sorted(root.iterdir()) if is_run_dir(d) and (d / CHECKPOINT_FILE).is_file()]
    assert len(runs) >= 7
    from dataclasses import replace

    for run in runs:
        kind, seed = kind_of(run.name), int(run.name.rpartition("-s")[2])
        saved = load_run(run).settings
        # but for the simulation model that scores it, the posture of the CPG re-tuned for it, the
        # charge for chattering commands and the walking gate: the committed runs were scored by the
        # velocity-servo model, with chatter free and no gate, and the commands now start the same run on
        # the MX-28 model, charged and gated
        assert saved.task.sim_model == "velocity-servo/0" and saved.task.jump_weight == 0.0, run.name
        started = variant_settings(config, kind, seed)
        assert started.task.sim_model == CURRENT_MODEL and started.task.world_seed == seed
        assert started.task.jump_weight == JUMP_WEIGHT
        assert saved.task.criterion is None and started.task.criterion == WALKING
        same_model = replace(started, task=replace(started.task, sim_model=saved.task.sim_model,
                                                   world_seed=saved.task.world_seed,
                                                   posture=saved.task.posture, jump_weight=0.0,
                                                   criterion=saved.task.criterion))
        assert saved == same_model, run.name


def test_the_functional_analysis_compares_feedback_on_a_slope(config):
    from symgait.study import run_functional

    paths = run_functional(config)
    assert (config.results_dir / "functional" / "functional_slope.png") in paths
    table = pd.read_csv(config.results_dir / "functional" / "functional_slope.csv")
    assert list(table["controller"][:2]) == ["cpg-short", "cpg-short-fb"]
    assert (table["slope"] == -16.0).all() and table["standing_pitch"].notna().all()
    # the robot stands pitched forward on a downhill slope: the pitch sensor reads the slope
    assert (table["standing_pitch"] > 0.2).all()

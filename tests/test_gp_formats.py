"""Hostile and corrupt genome, population and engine-state files are rejected with FormatError."""

import json

import pytest

from symgait.gp import GPConfig, GPEngine, Genome, PrimitiveSet, evolve, population_from_dict
from symgait.gp.bench import hash_fitness
from symgait.serialize import FormatError
from symgait.walking import FEEDBACK_INPUTS, PHASE

GAIT = {"phase": PHASE, "inputs": FEEDBACK_INPUTS}  # the walking task's terminal names (PrimitiveSet.gait)

CONFIG = GPConfig(primitives=PrimitiveSet.gait(**GAIT, feedback=True), population_size=12)
SYMBOLS = CONFIG.primitives.terminals


@pytest.fixture(scope="module")
def state():
    engine = GPEngine(config=CONFIG, seed=1)
    evolve(hash_fitness, engine=engine, generations=2)
    return json.loads(json.dumps(engine.to_state()))


def _genome(tree):
    return {"format": "symgait-genome/1", "formulas": {"knee": tree}}


@pytest.mark.parametrize("tree, message", [
    (["exec", "phi"], "unknown operator 'exec'"),
    (["sin", "phi", "phi"], "takes 1 arguments"),
    (["add", "phi"], "at least 2 arguments"),
    ("__import__('os').system('true')", "unknown symbol"),
    (["pow", "phi", 0.5], "integer exponent"),
    ({"op": "sin"}, "malformed node"),
    (True, "boolean"),
    ([["sin"], "phi"], "malformed node"),
    ([], "malformed node"),
])
def test_hostile_genome_trees_are_rejected(tree, message):
    with pytest.raises(FormatError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Genome.from_dict(_genome(tree), symbols=SYMBOLS)


def test_genome_structure_errors_name_the_problem():
    with pytest.raises(FormatError, match="format"):
        Genome.from_dict({"format": "pickle", "formulas": {}}, symbols=SYMBOLS)
    with pytest.raises(FormatError, match="non-empty object"):
        Genome.from_dict({"format": "symgait-genome/1", "formulas": ["phi"]}, symbols=SYMBOLS)
    with pytest.raises(FormatError, match="do not match the configured slots"):
        Genome.from_dict(_genome("phi"), symbols=SYMBOLS, slots=CONFIG.slots)
    # A sensory leaf in a run without feedback is an unknown symbol.
    with pytest.raises(FormatError, match="unknown symbol 'roll'"):
        Genome.from_dict(_genome("roll"), symbols=("phi",))
    with pytest.raises(FormatError, match="genome 0"):
        population_from_dict({"format": "symgait-population/1", "slots": ["knee"], "genomes": [["phi", "x"]]},
                             symbols=SYMBOLS)


def _corrupt(state, path, value):
    data = json.loads(json.dumps(state))
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize("path, value, message", [
    (("format",), "symgait-gp-engine/0", "format"),
    (("config", "population_size"), "12", "population_size"),
    (("config", "primitives", "functions"), [["system", 1.0]], "unknown name 'system'"),
    (("config", "eval"), "os.system('true')", "unknown keys"),
    (("seed",), -1, "'seed'"),
    (("rng", "bit_generator"), "MT19937", "PCG64"),
    (("rng", "state", "state"), "123", "PCG64"),
    (("population",), [], "list of 12 genomes"),
    (("population", 0, 0), ["exec", "phi"], "unknown operator 'exec'"),
    (("population", 0, 0), ["sin", "phi", 1], "takes 1 arguments"),
    (("population", 3), ["phi"], "one per slot"),
    (("cache", "fitness"), "high", "equal length"),
    (("cache", "fitness", 0), "1e9", "not a number"),
    (("hall_of_fame", 0, "complexity"), 1, "does not match"),
    (("hall_of_fame", 0, "genome"), {"knee": "phi"}, "do not match the configured slots"),
    (("history",), [{}], "list of 2 generations"),
    (("history", 0, "best"), "best", "'best' must be a number"),
])
def test_corrupt_engine_states_are_rejected(state, path, value, message):
    with pytest.raises(FormatError, match=message):
        GPEngine.from_state(_corrupt(state, path, value))


def test_population_genomes_breaking_the_limits_are_rejected(state):
    deep = "phi"
    for _ in range(CONFIG.max_depth + 1):
        deep = ["sin", deep]
    with pytest.raises(FormatError, match="deeper than"):
        GPEngine.from_state(_corrupt(state, ("population", 0, 0), deep))


def test_truncated_and_non_json_files_are_rejected(state, tmp_path):
    text = json.dumps(state)
    cases = {"truncated.json": text[: len(text) // 2].encode(), "empty.json": b"",
             "binary.json": b"\x80\x04\x95pickle", "nested.json": b"[" * 100_000 + b"]" * 100_000}
    for name, content in cases.items():
        path = tmp_path / name
        path.write_bytes(content)
        with pytest.raises(FormatError, match=name):
            GPEngine.load(path)
    with pytest.raises(FormatError, match="truncated"):
        GPEngine.load(tmp_path / "truncated.json")
    with pytest.raises(FormatError, match="cannot read"):
        GPEngine.load(tmp_path / "missing.json")

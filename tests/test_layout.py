"""The package's layout: no import circles, the engine and the simulation apart, the README's map true."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "symgait"


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        mods[name[:-len(".__init__")] if name.endswith(".__init__") else name] = path
    return mods


def _imports(name: str, path: Path, mods) -> set[str]:
    """Every symgait module ``name`` imports, at the top, in functions or for type checking alike."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                full = f"{base}.{alias.name}"
                found.add(full if full in mods else base)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {m for m in found if m in mods and m != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def _graph():
    mods = _modules()
    return {name: _imports(name, path, mods) for name, path in mods.items()}


def test_no_import_circles():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_gp_engine_never_imports_the_simulation_nor_the_simulation_the_gp():
    graph = _graph()
    for name, deps in graph.items():
        if name.startswith("symgait.gp"):
            assert not any(d.startswith("symgait.sim") for d in deps), name
            assert "dartpy" not in (PACKAGE / "gp").joinpath(name.split(".")[-1] + ".py").read_text() \
                if name != "symgait.gp" else True
        if name.startswith("symgait.sim"):
            assert not any(d.startswith(("symgait.gp", "symgait.evolution")) for d in deps), name


def test_the_gp_engine_takes_its_terminals_from_the_task_not_from_the_sensors_or_the_gaits():
    for name, deps in _graph().items():
        if name.startswith("symgait.gp"):
            assert not any(d.startswith(("symgait.walking", "symgait.sim", "symgait.study")) for d in deps), name


# Modules that must import without DART: the engine (never DART), the observation layout beside the
# sensors that fill it (read by controllers and the exporter), and the gait semantics and tasks.
DART_FREE = ("symgait.gp", "symgait.gp.bench", "symgait.gp.regression", "symgait.sim", "symgait.sim.observation",
             "symgait.walking", "symgait.operators", "symgait.serialize", "symgait.robot")


def _loads_dartpy(statements: str) -> bool:
    code = f"import sys\n{statements}\nprint('dartpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()[-1] == "True"


def test_the_engine_the_observation_layout_and_the_gait_semantics_never_load_dart():
    gp_modules = sorted(m for m in _modules() if m.startswith("symgait.gp"))
    assert not _loads_dartpy("\n".join(f"import {m}" for m in (*DART_FREE, *gp_modules)))
    # the probe sees DART when it is loaded: the simulation imports it on first use of a name
    assert _loads_dartpy("import symgait.sim\nsymgait.sim.WorldConfig")


def test_the_simulation_resolves_every_public_name_lazily():
    import importlib

    import symgait.sim as sim

    assert set(sim._HOMES) == set(sim.__all__)
    for name, home in sim._HOMES.items():
        assert getattr(sim, name) is getattr(importlib.import_module(f"symgait.sim.{home}"), name), name
    assert set(sim.__all__) <= set(dir(sim))
    try:
        sim.no_such_name
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:
        raise AssertionError("an unknown name must raise AttributeError")


def test_no_module_name_in_two_places():
    """A module (or package) name means one thing: ``sensors`` and ``sim/_sensors``, ``gp/tasks`` and
    ``walking`` were two. ``bench`` is the one exception: each area's ``symgait bench <area>``."""
    names = Counter(p.stem.lstrip("_") for p in PACKAGE.rglob("*.py") if p.name != "__init__.py")
    names.update(p.name for p in PACKAGE.rglob("*") if p.is_dir() and (p / "__init__.py").is_file())
    twice = {n: k for n, k in names.items() if k > 1 and n != "bench"}
    assert twice == {}, twice


def test_the_library_never_imports_click():
    for path in PACKAGE.rglob("*.py"):
        if path.relative_to(PACKAGE).parts[0] != "cli":
            assert not re.search(r"^\s*(import click|from click)", path.read_text(encoding="utf-8"), re.M), path


def test_the_readme_layout_names_every_module_of_the_package():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = text[text.index("## Layout"):text.index("## Results")]
    named = set(re.findall(r"`([a-z_]+(?:\.py|/))`", layout))
    entries = {p.name + "/" if p.is_dir() else p.name for p in PACKAGE.iterdir()
               if p.name not in ("__init__.py", "__pycache__")}
    assert entries <= named, sorted(entries - named)
    assert {n for n in named if n.endswith(".py")} <= entries

"""The BLAS kernels are pinned, so an episode is the same number on any x86-64 CPU (symgait.blas).

The golden episode is the hand-tuned CPG on the first held-out world of seed 100; after an intended
change to the simulation, refresh it and say so in the commit:

    SYMGAIT_UPDATE_GOLDEN=1 python -m pytest tests/test_blas.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from symgait.blas import REFERENCE_CORE, _cpu_flags

GOLDEN = Path(__file__).parent / "golden" / "episode_baseline_seed100.json"
UPDATE = os.environ.get("SYMGAIT_UPDATE_GOLDEN") == "1"
KEYS = ("distance", "velocity", "lateral_drift", "energy", "cost_of_transport", "saturated_fraction")

needs_avx2 = pytest.mark.skipif(not {"avx2", "fma"} <= _cpu_flags(), reason="the reference kernels need AVX2 and FMA")


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    env.update(extra)
    return env


def _python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(**env), timeout=300)


def _episode(**env) -> dict:
    proc = subprocess.run([sys.executable, "-m", "symgait.cli", "simulate", "--controller", "baseline",
                           "--episodes", "1", "--seed", "100", "--duration", "6", "--json"],
                          capture_output=True, text=True, env=_env(**env), timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    episode = data["per_episode"][0] if "per_episode" in data else data
    return {k: repr(episode[k]) for k in KEYS}


@needs_avx2
def test_importing_symgait_first_pins_the_reference_kernels():
    proc = _python("import symgait, numpy; from symgait.blas import check_blas; print(check_blas())")
    assert proc.returncode == 0 and proc.stdout.strip() == REFERENCE_CORE, proc.stderr
    assert "BlasWarning" not in proc.stderr


def test_the_users_choice_of_kernels_is_kept_and_warned_about():
    proc = _python("import symgait, numpy; from symgait.blas import check_blas; print(check_blas()); check_blas()",
                   OPENBLAS_CORETYPE="Prescott")
    assert proc.returncode == 0 and proc.stdout.strip() not in ("", REFERENCE_CORE), proc.stderr  # OpenBLAS: "Katmai"
    assert proc.stderr.count("BlasWarning") == 1 and "OPENBLAS_CORETYPE=Haswell" in proc.stderr


@needs_avx2
def test_numpy_loaded_first_cannot_be_pinned_and_says_how_to_fix_it():
    # Only where the machine's own choice is not the reference one is there anything to warn about.
    proc = _python("import numpy, symgait; from symgait.blas import check_blas; print(check_blas())")
    assert proc.returncode == 0, proc.stderr
    warned = "BlasWarning" in proc.stderr and "import symgait before numpy" in proc.stderr
    assert warned == (proc.stdout.strip() != REFERENCE_CORE)


@needs_avx2
def test_an_episode_under_the_pinned_kernels_is_the_golden_one():
    episode = _episode()
    if UPDATE:
        GOLDEN.write_text(json.dumps(episode, indent=1) + "\n", encoding="utf-8")
    assert GOLDEN.is_file(), f"{GOLDEN} is missing; create it with SYMGAIT_UPDATE_GOLDEN=1"
    assert episode == json.loads(GOLDEN.read_text(encoding="utf-8"))


@needs_avx2
def test_other_kernels_make_another_episode():
    # Why the pin: the SSE3 kernels, which every x86-64 CPU runs, change the episode's numbers.
    assert _episode(OPENBLAS_CORETYPE="Prescott") != json.loads(GOLDEN.read_text(encoding="utf-8"))

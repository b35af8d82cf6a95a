"""Golden files: a fixed gait's generated Python and C, compared with the committed copies.

After an intended change to the generators or templates, refresh them and review the diff:

    SYMGAIT_UPDATE_GOLDEN=1 python -m pytest tests/test_export_golden.py
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

import pytest
from _export_helpers import feedback_spec

from symgait.export import render_c, render_python

GOLDEN = Path(__file__).parent / "golden"
UPDATE = os.environ.get("SYMGAIT_UPDATE_GOLDEN") == "1"


def _generated() -> dict[str, str]:
    spec = feedback_spec()
    files = {f"python/{name}": text for name, text in {"golden_gait.py": render_python(spec)}.items()}
    files.update({f"c/{name}": text for name, text in render_c(spec).items()})
    return files


@pytest.mark.parametrize("relative", sorted(_generated()))
def test_generated_code_matches_golden_copy(relative):
    text = _generated()[relative]
    path = GOLDEN / relative
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8", newline="\n")
    assert path.is_file(), f"{path} is missing; create it with SYMGAIT_UPDATE_GOLDEN=1"
    golden = path.read_text(encoding="utf-8")
    if text != golden:
        diff = "".join(difflib.unified_diff(golden.splitlines(True), text.splitlines(True),
                                            f"golden/{relative}", "generated", n=2))
        pytest.fail(f"generated {relative} differs from the golden copy (refresh with "
                    f"SYMGAIT_UPDATE_GOLDEN=1 if intended):\n{diff[:4000]}")

"""Where the project's data directories are (models/, templates/), for a source or editable install."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["project_root", "models_dir", "templates_dir", "DataDirError"]


class DataDirError(FileNotFoundError):
    """symgait's data directories (models/, templates/) cannot be found; the message says the fix."""


def project_root() -> Path:
    """The checkout holding symgait/, models/ and templates/ (override with SYMGAIT_ROOT)."""
    env = os.environ.get("SYMGAIT_ROOT")
    root = Path(env) if env else Path(__file__).resolve().parents[1]
    if not (root / "models").is_dir():
        raise DataDirError(
            f"symgait data directory 'models/' not found under {root}; install symgait from its "
            "checkout with 'pip install -e .' or set SYMGAIT_ROOT to the checkout")
    return root


def models_dir() -> Path:
    return project_root() / "models"


def templates_dir() -> Path:
    return project_root() / "templates"

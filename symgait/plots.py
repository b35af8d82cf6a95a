"""Plots (PNG, matplotlib's Agg backend): functional analysis of gaits and evolution progress."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_functional", "plot_history", "plot_reflex", "plot_slope_sweep"]

# (title, [(column, label)], unit) of each panel of the functional analysis.
_PANELS = (
    ("torso roll", [("roll", "roll")], "rad"),
    ("torso pitch", [("pitch", "pitch")], "rad"),
    ("centre of mass, lateral", [("com_y", "CoM y")], "m"),
    ("centre of mass, height", [("com_z", "CoM z")], "m"),
    ("centre of pressure - CoM", [("cop_x", "CoP x"), ("cop_y", "CoP y")], "m"),
    ("foot load (fraction of weight)", [("load_l", "left"), ("load_r", "right")], ""),
    ("sole clearance", [("clear_l", "left"), ("clear_r", "right")], "m"),
    ("forward progress", [("com_x", "CoM x")], "m"),
)


def plot_functional(results: Mapping[str, object], path: Path, *, t_range: tuple[float, float] | None = None) -> Path:
    """One column per controller (label -> EpisodeResult with a time series), one row per quantity."""
    labels = list(results)
    fig, axes = plt.subplots(len(_PANELS), len(labels), figsize=(5.5 * len(labels), 2.0 * len(_PANELS)),
                             sharex="col", squeeze=False)
    for col, label in enumerate(labels):
        ts = results[label].timeseries
        if t_range is not None:
            ts = ts[(ts["t"] >= t_range[0]) & (ts["t"] <= t_range[1])]
        for row, (title, columns, unit) in enumerate(_PANELS):
            ax = axes[row][col]
            for name, curve in columns:
                ax.plot(ts["t"], ts[name], lw=0.9, label=curve)
            ax.set_ylabel(unit)
            ax.set_title(f"{label}: {title}" if row == 0 else title, fontsize=9)
            if len(columns) > 1:
                ax.legend(fontsize=7, loc="upper right")
            ax.grid(alpha=0.3)
        axes[-1][col].set_xlabel("time (s)")
    for row in range(len(_PANELS)):  # same y range across controllers makes them comparable
        lo = min(axes[row][c].get_ylim()[0] for c in range(len(labels)))
        hi = max(axes[row][c].get_ylim()[1] for c in range(len(labels)))
        for c in range(len(labels)):
            axes[row][c].set_ylim(lo, hi)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_reflex(timeseries, reflex, path: Path, *, label: str = "", marks: Mapping[str, float] | None = None) -> Path:
    """What the sensory pathways did over one episode: torso pitch and roll, the centre of pressure,
    the reflex terms (``symgait.walking.reflex_terms``: target with sensors minus inputs held) and progress;
    ``marks``: label -> time (s) of an event drawn on every panel, e.g. the CoM reaching a slope."""
    terms = [c for c in reflex.columns if c.startswith("reflex_")]
    panels = [("torso pitch and roll", timeseries, [("pitch", "pitch"), ("roll", "roll")], "rad"),
              ("centre of pressure - CoM", timeseries, [("cop_x", "CoP x"), ("cop_y", "CoP y")], "m"),
              ("reflex: target with sensors - inputs held", reflex,
               [(c, c.removeprefix("reflex_")) for c in terms], "rad"),
              ("forward progress", timeseries, [("com_x", "CoM x")], "m")]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.2 * len(panels)), sharex=True)
    for ax, (title, frame, columns, unit) in zip(axes, panels):
        for name, curve in columns:
            ax.plot(frame["t"], frame[name], lw=0.9, label=curve)
        ax.set_title(f"{label}: {title}" if label and ax is axes[0] else title, fontsize=9)
        ax.set_ylabel(unit)
        if len(columns) > 1:
            ax.legend(fontsize=7, loc="upper right", ncol=2)
        ax.grid(alpha=0.3)
        for mark, t in (marks or {}).items():
            ax.axvline(t, color="0.3", lw=0.8, ls="--")
            if ax is axes[0]:
                ax.annotate(mark, (t, 1.0), xycoords=("data", "axes fraction"), fontsize=7, rotation=90,
                            va="top", ha="right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_history(history: Sequence[dict], path: Path) -> Path:
    """Best and median fitness, and the best individual's velocity, over generations."""
    gens = [h["generation"] for h in history]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.5))
    ax1.plot(gens, [h["best"] for h in history], label="best")
    ax1.plot(gens, [h["median"] for h in history], label="median")
    ax1.set_xlabel("generation")
    ax1.set_ylabel("fitness")
    ax1.legend()
    ax1.grid(alpha=0.3)
    ax2.plot(gens, [h.get("best_velocity") for h in history], color="C2")
    ax2.set_xlabel("generation")
    ax2.set_ylabel("velocity of the best (m/s)")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def plot_slope_sweep(table, path: Path, ranges=None) -> Path:
    """Velocity against slope angle, and per controller the slopes it walked (dots), failed (crosses)
    and its walkable range (bar). ``table`` has controller, slope, velocity and ``walked`` (or fell);
    ``ranges`` maps controller -> (from, to) or (None, None)."""
    names = list(dict.fromkeys(table["controller"]))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, max(3.8, 0.32 * len(names) + 1.2)))
    ax1.set_prop_cycle(color=plt.cm.tab20.colors)  # the default cycle repeats after 10 controllers
    for i, name in enumerate(names):
        rows = table[table["controller"] == name].sort_values("slope")
        ax1.plot(rows["slope"], rows["velocity"], marker="o", ms=3, label=name)
        walked = (rows["walked"] if "walked" in rows else ~rows["fell"].astype(bool)).astype(bool)
        colour = ax1.lines[-1].get_color()
        lo, hi = (ranges or {}).get(name, (None, None))
        if lo is not None:
            ax2.plot([lo, hi], [i, i], lw=6, alpha=0.35, color=colour, solid_capstyle="butt")
        ax2.plot(rows["slope"][walked], [i] * int(walked.sum()), "o", ms=4, color=colour)
        ax2.plot(rows["slope"][~walked], [i] * int((~walked).sum()), "x", ms=4, color="0.4")
    ax1.set_xlabel("slope (deg, + uphill)")
    ax1.set_ylabel("mean forward velocity (m/s)")
    ax1.legend(fontsize=7, ncol=2)
    ax2.set_yticks(range(len(names)), names, fontsize=8)
    ax2.invert_yaxis()
    ax2.set_xlabel("slope (deg, + uphill)")
    ax2.set_title("walked (dot: the walking criterion), failed (x), walkable range (bar)", fontsize=9)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)

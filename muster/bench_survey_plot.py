"""The plot of `muster bench survey` (matplotlib, Agg): SURVEY Fig. 12, one panel per strategy
with, for the chosen robots R1..R10, blue bars of the mean distance driven (left axis) beside
yellow bars of the mean convergence time (right axis: metres and seconds do not share a
scale).

Imported only when a plot is written (matplotlib takes about a second to import).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

BLUE, YELLOW = "#1f77b4", "#f2c21b"  # Fig. 12's colours
WIDTH = 0.4


def build_survey(report: dict) -> Figure:
    """The figure of a bench survey report (its "results", "robots", "subtasks", "runs")."""
    results = report["results"]
    cols = min(3, len(results))
    rows = -(-len(results) // cols)
    fig, axes = plt.subplots(rows, cols, squeeze=False, figsize=(4.2 * cols, 3.2 * rows))
    for ax, r in zip(axes.flat, results):
        _panel(ax, r)
    for ax in list(axes.flat)[len(results):]:
        ax.set_visible(False)
    fig.suptitle(f"bench survey: {report['robots']} robots, {report['subtasks']} subtasks, "
                 f"{report['runs']} run{'' if report['runs'] == 1 else 's'} per strategy "
                 "(blue: distance m, yellow: convergence s)", fontsize=9)
    fig.tight_layout()
    return fig


def _panel(ax: Axes, result: dict) -> None:
    # A robot that never converged keeps its place at zero height rather than vanishing.
    robots = result["robots"]
    xs = range(len(robots))
    dist = [a["distance_m"] or 0.0 for a in robots]
    conv = [a["convergence_s"] or 0.0 for a in robots]
    ax.bar([x - WIDTH / 2 for x in xs], dist, WIDTH, color=BLUE, label="distance (m)")
    twin = ax.twinx()
    twin.bar([x + WIDTH / 2 for x in xs], conv, WIDTH, color=YELLOW, label="convergence (s)")
    ax.set_xticks(list(xs), [f"R{a['rank']}" for a in robots])
    ax.set_ylabel("mean distance (m)", fontsize=7, color=BLUE)
    twin.set_ylabel("mean convergence (s)", fontsize=7, color="#9a7a00")
    ax.set_title(f"{result['strategy']} ({result['achieved'] * 100:.0f} % achieved)",
                 fontsize=8)
    for a in (ax, twin):
        a.tick_params(labelsize=7)
        a.set_ylim(0, max(dist if a is ax else conv, default=0.0) * 1.15 or 1.0)


def plot_survey(report: dict, path: str | Path) -> Path:
    """Write the report's plot as a PNG at `path` (its directory made); the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = build_survey(report)
    try:
        fig.savefig(out, dpi=110)
    finally:
        plt.close(fig)
    return out

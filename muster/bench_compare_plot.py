"""The plot of `muster bench compare` (matplotlib, Agg): one bar per strategy of its mean
makespan over the achieved runs, labelled with the share of runs achieved; a second panel of
the mean gap to the optimum when some strategy has one (PSPLIB instances with a table).

Imported only when a plot is written: importing matplotlib takes about a second (measured
on this 2-core machine), which `muster bench --help` and runs without a plot need not pay.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

COLOURS = plt.get_cmap("tab10").colors  # one per strategy, as the benches draw them


def build_compare(report: dict) -> Figure:
    """The figure of a bench compare report (its "results" and "mission" or "suite")."""
    results = report["results"]
    with_gap = any(r["gap_pct"] is not None for r in results)
    fig, axes = plt.subplots(1, 2 if with_gap else 1, squeeze=False,
                             figsize=(4.0 + 3.0 * with_gap + 0.5 * len(results), 3.6))
    names = [r["strategy"] for r in results]
    _bars(axes[0][0], names, [r["makespan"] for r in results],
          [f"{_num(r['makespan'])} s\n{r['achieved'] * 100:.0f} % achieved" for r in results],
          "mean makespan over the achieved runs (sim s)")
    if with_gap:
        _bars(axes[0][1], names, [r["gap_pct"] for r in results],
              [_pct(r["gap_pct"]) for r in results], "mean gap to the optimum (%)")
    where = Path(report.get("mission") or report.get("suite") or "").name
    runs = report["runs_per_instance"]
    fig.suptitle(f"bench compare: {where} ({runs} run{'' if runs == 1 else 's'} per mission "
                 f"from seed {report['seed']})", fontsize=9)
    fig.tight_layout()
    return fig


def _bars(ax: Axes, names: list[str], values: list[float | None], labels: list[str],
          title: str) -> None:
    # A strategy with no value (nothing achieved) keeps its place at zero height: its label
    # says why, rather than the bar silently missing.
    heights = [0.0 if v is None else v for v in values]
    bars = ax.bar(names, heights, color=[COLOURS[i % len(COLOURS)] for i in range(len(names))])
    for bar, value, label in zip(bars, values, labels):
        ax.annotate(label if value is not None else "none achieved",
                    (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center", va="bottom", fontsize=7, xytext=(0, 2),
                    textcoords="offset points")
    ax.set_title(title, fontsize=8)
    ax.set_ylim(0, max(heights, default=0.0) * 1.15 or 1.0)
    ax.tick_params(labelsize=7)
    ax.grid(axis="y", lw=0.3, alpha=0.5)


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f} %"


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f}"


def plot_compare(report: dict, path: str | Path) -> Path:
    """Write the report's plot as a PNG at `path` (its directory made); the path."""
    return save_png(build_compare(report), path)


def save_png(fig: Figure, path: str | Path) -> Path:
    """Write `fig` as a PNG at `path` (its directory made) and close it (pyplot keeps every
    open figure otherwise); the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(out, dpi=110)
    finally:
        plt.close(fig)
    return out

"""The plot of `muster bench noise` (matplotlib, Agg): the mean makespan against the noise
level, one line per strategy, error bars of one standard deviation over the achieved runs."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .bench_compare_plot import COLOURS, plt, save_png


def build_noise(report: dict) -> Figure:
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    names = list(dict.fromkeys(r["strategy"] for r in report["results"]))
    for i, name in enumerate(names):
        # A level with nothing achieved has no point: the line goes through the others.
        pts = [(r["noise"], r["makespan"]["mean"], r["makespan"]["stdev"])
               for r in report["results"] if r["strategy"] == name
               and r["makespan"]["mean"] is not None]
        if pts:
            xs, ys, errs = zip(*pts)
            ax.errorbar(xs, ys, yerr=errs, marker="o", ms=4, capsize=3, lw=1.2,
                        color=COLOURS[i % len(COLOURS)], label=name)
    ax.set_xlabel("noise (durations and speeds x U(1-x, 1+x))", fontsize=8)
    ax.set_ylabel("makespan (sim s)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(lw=0.3, alpha=0.5)
    ax.legend(fontsize=7)
    missions = ", ".join(Path(m).name for m in report["missions"])
    ax.set_title(f"bench noise: {missions} ({report['runs']} runs per point)", fontsize=9)
    fig.tight_layout()
    return fig


def plot_noise(report: dict, path: str | Path) -> Path:
    """Write the report's plot as a PNG at `path` (its directory made); the path."""
    return save_png(build_noise(report), path)

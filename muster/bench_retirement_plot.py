"""The plot of `muster bench retirement` (matplotlib, Agg): per scenario a group of bars, the
solver's participation (muster solve --objective value) first, then each strategy's in its
muster sim run; a run that left a mandatory task undone is hatched."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from .bench_compare_plot import COLOURS, plt, save_png


def build_retirement(report: dict) -> Figure:
    results = report["results"]
    names = list(dict.fromkeys(n for r in results for n in r["strategies"]))
    series = ["solve", *names]
    fig, ax = plt.subplots(figsize=(3.0 + 0.35 * len(series) * len(results), 3.6))
    width = 0.8 / len(series)
    for i, name in enumerate(series):
        xs, hs, hatch = [], [], []
        for k, r in enumerate(results):
            got = r["participation"] if name == "solve" else r["strategies"][name]["participation"]
            xs.append(k + (i - (len(series) - 1) / 2) * width)
            hs.append(got or 0.0)  # (no solution: a bar of zero, the table says why)
            hatch.append(name != "solve" and not r["strategies"][name]["achieved"])
        bars = ax.bar(xs, hs, width, label=name, color="black" if name == "solve"
                      else COLOURS[(i - 1) % len(COLOURS)])
        for bar, h in zip(bars, hatch):
            if h:
                bar.set_hatch("//")
    ax.set_xticks(range(len(results)), [f"scenario {r['scenario']}" for r in results])
    ax.set_ylabel("participation (value of optional tasks)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(axis="y", lw=0.3, alpha=0.5)
    ax.legend(fontsize=6, ncol=3)
    ax.set_title(f"bench retirement: solver (up to {report['seconds']:g} s) vs strategies "
                 "(hatched: mandatory task undone)", fontsize=8)
    fig.tight_layout()
    return fig


def plot_retirement(report: dict, path: str | Path) -> Path:
    """Write the report's plot as a PNG at `path` (its directory made); the path."""
    return save_png(build_retirement(report), path)

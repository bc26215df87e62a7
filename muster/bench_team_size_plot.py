"""The plot of `muster bench team-size` (matplotlib, Agg), DPTSS Fig. 1's layout: left the
completion time, right the team's total path length, against the team size, one line per
strategy with error bars of one standard deviation over the achieved runs. (The paper's right
panel is in mm on 5 m Webots worlds; muster's missions are in metres.)"""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .bench_compare_plot import COLOURS, plt, save_png


def build_team_size(report: dict) -> Figure:
    """The figure of a bench team-size report (its "results", "mission", "seeds", "seed")."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.0, 3.6))
    names = list(dict.fromkeys(r["strategy"] for r in report["results"]))
    for i, name in enumerate(names):
        mine = [r for r in report["results"] if r["strategy"] == name]
        colour = COLOURS[i % len(COLOURS)]
        _line(left, mine, "completion_time", name, colour)
        _line(right, mine, "path_length", name, colour)
    _axes(left, "mission completion time (sim s)")
    _axes(right, "total path length (m)")
    left.legend(fontsize=7)
    seeds = report["seeds"]
    fig.suptitle(f"bench team-size: {Path(report['mission']).name} ({seeds} "
                 f"seed{'' if seeds == 1 else 's'} per size from seed {report['seed']}, random "
                 "starts)", fontsize=9)
    fig.tight_layout()
    return fig


def _line(ax: Axes, results: list[dict], key: str, name: str, colour: tuple) -> None:
    # A size with nothing achieved has no point: the line goes through the others.
    pts = [(r["robots"], r[key]["mean"], r[key]["stdev"]) for r in results
           if r[key]["mean"] is not None]
    if not pts:
        return
    xs, ys, errs = zip(*pts)
    ax.errorbar(xs, ys, yerr=errs, marker="o", ms=4, capsize=3, lw=1.2, color=colour,
                label=name)


def _axes(ax: Axes, title: str) -> None:
    ax.set_title(title, fontsize=8)
    ax.set_xlabel("robots", fontsize=8)
    # From zero (Fig. 1's "varies little" is seen against the whole height), with room above
    # the highest error bar's cap, which the autoscaled top cuts through.
    ax.set_ylim(0, ax.get_ylim()[1] * 1.06)
    ax.tick_params(labelsize=7)
    ax.grid(lw=0.3, alpha=0.5)


def plot_team_size(report: dict, path: str | Path) -> Path:
    """Write the report's plot as a PNG at `path` (its directory made); the path."""
    return save_png(build_team_size(report), path)

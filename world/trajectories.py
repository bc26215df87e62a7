"""A run's trajectory plot (matplotlib, Agg): each robot's track over the mission map, with its
zones, obstacles and chargers, the boxes and items (start pose dashed or hollow, their path
dotted, final pose filled) and where robots died (✕).

Up to PANEL_ROBOTS robots share one map, with the legend to its right; a larger fleet gets one
small map per robot type (a type with more robots gets several, at most PANEL_ROBOTS on each),
each with its legend below it, so that 30 tracks can still be told apart.

World-side code: the run's data comes in as plain values (`muster report` reads them from the
event log with monitor.metrics), never as the log. `build_trajectories` returns the Figure
(tests inspect its artists); `plot_trajectories` writes the PNG.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from missions.model import Mission  # noqa: E402

from .render import box_patch, draw_map  # noqa: E402

Track = Sequence[tuple[float, float, float]]  # (t, x, y)
ObjectTrack = Sequence[tuple[float, float, float, float]]  # (t, x, y, theta)
DeathSpot = tuple[str, float, float]  # (robot, x, y)

PANEL_ROBOTS = 12  # robots on one map at most; beyond, tracks cross too often to follow
_TAB20 = plt.get_cmap("tab20").colors
_COLOURS = _TAB20[0::2] + _TAB20[1::2]  # the 10 strong hues first, then their light twins
_BOX, _BOX_EDGE, _ITEM = "#a1887f", "#4e342e", "#ffb300"
_MAP_IN, _PANEL_IN = 7.0, 3.6  # longest arena side on the one map / on each small map
_LEGEND_RIGHT_IN = 1.9
_PANEL_COLS = 3


def panels(mission: Mission, robots: Iterable[str]) -> list[tuple[str, list[str]]]:
    """(title, robot ids) of each map: one map for all when there are at most PANEL_ROBOTS,
    else one per robot type in fleet order, a type's robots split evenly over as few maps of at
    most PANEL_ROBOTS as hold them."""
    ids = list(robots)
    if len(ids) <= PANEL_ROBOTS:
        return [("", ids)]
    by_type: dict[str, list[str]] = {}
    for r in ids:
        kind = mission.robot_by_id[r].type if r in mission.robot_by_id else "other"
        by_type.setdefault(kind, []).append(r)
    out = []
    for kind, members in by_type.items():
        size = math.ceil(len(members) / math.ceil(len(members) / PANEL_ROBOTS))  # even split
        chunks = [members[i:i + size] for i in range(0, len(members), size)]
        for chunk in chunks:
            span = f"{chunk[0]}–{chunk[-1]}" if len(chunks) > 1 else f"{len(chunk)} robots"
            out.append((f"{kind} ({span})", chunk))
    return out


def build_trajectories(mission: Mission, tracks: Mapping[str, Track],
                       objects: Mapping[str, ObjectTrack] | None = None,
                       deaths: Sequence[DeathSpot] = (), title: str = "") -> Figure:
    """The trajectory plot as a Figure: `tracks` per robot, `objects` (box/item id -> its
    sampled poses; none: the objects at their start), `deaths` (where each dead robot was
    last seen)."""
    robots = _robots(mission, tracks)
    groups = panels(mission, robots)
    a = mission.arena
    objects = objects or {}
    dead = {r: (x, y) for r, x, y in deaths}
    title = title or f"{mission.id}: trajectories"
    if len(groups) == 1:
        fig = _one_map(a.width, a.height)
        ax = fig.axes[0]
        ax.set_title(title, fontsize=9)
        _panel(ax, mission, robots, tracks, objects, dead)
        ax.legend(handles=_robot_handles(ax) + _symbol_handles(bool(objects)), fontsize=6,
                  frameon=False, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        return fig
    fig, axes = _small_maps(a.width, a.height, len(groups))
    fig.suptitle(title, fontsize=10)
    for ax, (sub, ids) in zip(axes, groups):
        ax.set_title(sub, fontsize=8)
        _panel(ax, mission, ids, tracks, objects, dead)
        ax.legend(handles=_robot_handles(ax), fontsize=6, frameon=False, ncol=4,
                  loc="upper center", bbox_to_anchor=(0.5, -0.07), borderaxespad=0,
                  columnspacing=1.0, handlelength=1.5)
    fig.legend(handles=_symbol_handles(bool(objects)), fontsize=6, frameon=False, ncol=6,
               loc="lower center", bbox_to_anchor=(0.5, 0.0))
    return fig


def plot_trajectories(mission: Mission, tracks: Mapping[str, Track], path: str | Path,
                      title: str = "", objects: Mapping[str, ObjectTrack] | None = None,
                      deaths: Sequence[DeathSpot] = ()) -> Path:
    """Write the trajectory plot (see build_trajectories) to `path` (PNG); returns the path."""
    fig = build_trajectories(mission, tracks, objects, deaths, title)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)  # the layout is fixed in inches: no cropping, a known size
    plt.close(fig)
    return p


def _robots(mission: Mission, tracks: Mapping[str, Track]) -> list[str]:
    known = [r.id for r in mission.robots]
    return known + sorted(r for r in tracks if r not in mission.robot_by_id)


def _one_map(width: float, height: float) -> Figure:
    # Sizes in inches, fixed: the legend gets its own strip right of the arena, never on it.
    scale = _MAP_IN / max(width, height)
    w, h = max(3.0, width * scale), max(3.0, height * scale)
    left, bottom, top = 0.5, 0.4, 0.35
    fig = plt.figure(figsize=(left + w + _LEGEND_RIGHT_IN, bottom + h + top), dpi=100)
    fw, fh = fig.get_size_inches()
    _arena_axes(fig.add_axes((left / fw, bottom / fh, w / fw, h / fh)), width, height)
    return fig


def _small_maps(width: float, height: float, n: int) -> tuple[Figure, list[Axes]]:
    scale = _PANEL_IN / max(width, height)
    w, h = width * scale, height * scale
    legend_h = 0.62  # below each map: 12 robots in rows of 4
    cell_w, cell_h = w + 0.7, h + 0.35 + legend_h + 0.25
    cols = min(_PANEL_COLS, n)
    rows = math.ceil(n / cols)
    top, bottom = 0.45, 0.3
    fig = plt.figure(figsize=(cols * cell_w, top + rows * cell_h + bottom), dpi=100)
    fw, fh = fig.get_size_inches()
    axes = []
    for k in range(n):
        r, c = divmod(k, cols)
        x = c * cell_w + 0.45
        y = fh - top - (r + 1) * cell_h + legend_h + 0.25
        axes.append(_arena_axes(fig.add_axes((x / fw, y / fh, w / fw, h / fh)), width, height))
    return fig, axes


def _arena_axes(ax: Axes, width: float, height: float) -> Axes:
    ax.set_xlim(-0.2, width + 0.2)
    ax.set_ylim(-0.2, height + 0.2)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=6)
    return ax


def _panel(ax: Axes, mission: Mission, robots: Sequence[str], tracks: Mapping[str, Track],
           objects: Mapping[str, ObjectTrack], dead: Mapping[str, tuple[float, float]]) -> None:
    draw_map(ax, mission)
    _boxes_and_items(ax, mission, objects)
    for k, rid in enumerate(robots):
        col = _COLOURS[k % len(_COLOURS)]
        pts = [(p[1], p[2]) for p in tracks.get(rid, ())]
        if not pts and rid in mission.robot_by_id:
            pts = [mission.robot_by_id[rid].pose[:2]]
        if not pts:
            continue
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.plot(xs, ys, color=col, lw=1.1, alpha=0.9, label=rid, zorder=3, gid=f"track:{rid}")
        ax.plot(xs[0], ys[0], "o", color=col, ms=3.5, zorder=3)
        if rid not in dead:
            ax.plot(xs[-1], ys[-1], "s", color=col, ms=4, mec="black", mew=0.4, zorder=3)
    for rid in robots:
        if rid in dead:
            x, y = dead[rid]
            ax.plot(x, y, "X", color="red", ms=10, mec="black", mew=0.8, zorder=6,
                    gid=f"death:{rid}")
            ax.annotate(rid, (x, y), xytext=(5, 5), textcoords="offset points", fontsize=6,
                        color="#b71c1c", zorder=6)


def _boxes_and_items(ax: Axes, mission: Mission, objects: Mapping[str, ObjectTrack]) -> None:
    """Each box and item where it started, the path it travelled and where it ended; with no
    samples (a `muster sim` log) it is drawn, filled, where it started."""
    a = mission.arena
    min_r = 0.01 * max(a.width, a.height)  # a 10 cm item on a 20 m arena would be a dot
    for b in mission.boxes:
        path = [(b.pos[0], b.pos[1], 0.0)] + [(s[1], s[2], s[3]) for s in objects.get(b.id, ())]
        if len(path) > 1:
            ax.add_patch(box_patch(*path[0], b.size, fill=False, ec=_BOX_EDGE, lw=0.8, ls="--",
                                   zorder=2, gid=f"box-start:{b.id}"))
            ax.plot([p[0] for p in path], [p[1] for p in path], ":", color=_BOX_EDGE, lw=1.0,
                    zorder=2)
        x, y, th = path[-1]
        ax.add_patch(box_patch(x, y, th, b.size, fc=_BOX, ec=_BOX_EDGE, lw=0.8, zorder=4,
                               gid=f"box:{b.id}"))
        ax.text(x, y, b.id, fontsize=5, ha="center", va="center", zorder=4)
    for it in mission.items:
        r = max(it.radius, min_r)
        path = [tuple(it.pos)] + [(s[1], s[2]) for s in objects.get(it.id, ())]
        if len(path) > 1:
            ax.add_patch(patches.Circle(path[0], r, fill=False, ec="#ff8f00", lw=0.8,
                                        zorder=2, gid=f"item-start:{it.id}"))
            ax.plot([p[0] for p in path], [p[1] for p in path], ":", color="#ff8f00", lw=0.8,
                    zorder=2)
        ax.add_patch(patches.Circle(path[-1], r, fc=_ITEM, ec="black", lw=0.5, zorder=4,
                                    gid=f"item:{it.id}"))


def _robot_handles(ax: Axes) -> list:
    return [ln for ln in ax.get_lines() if (ln.get_gid() or "").startswith("track:")]


def _symbol_handles(sampled: bool) -> list:
    """The legend of the map's symbols; `sampled`: the objects' paths are known."""
    moved = [patches.Patch(fc=_BOX, ec=_BOX_EDGE, label="box at end (dashed: start)"),
             Line2D([], [], color=_ITEM, marker="o", ls="", ms=5, mec="black", mew=0.5,
                    label="item at end (hollow: start)"),
             Line2D([], [], color=_BOX_EDGE, ls=":", lw=1.0, label="object path")]
    unknown = [patches.Patch(fc=_BOX, ec=_BOX_EDGE, label="box at start (no samples)"),
               Line2D([], [], color=_ITEM, marker="o", ls="", ms=5, mec="black", mew=0.5,
                      label="item at start (no samples)")]
    return [Line2D([], [], color="grey", marker="o", ls="", ms=3.5, label="start"),
            Line2D([], [], color="grey", marker="s", ls="", ms=4, mec="black", mew=0.4,
                   label="end"),
            Line2D([], [], color="red", marker="X", ls="", ms=8, mec="black", mew=0.8,
                   label="died here"),
            *(moved if sampled else unknown)]

"""PNG pictures of the world (matplotlib, Agg backend: no display needed).

`render_frame` draws one `WorldState` over its mission: arena, obstacles, zones, chargers,
inspection points and dwell places, boxes (rotated) and items, robots coloured by the task they
work on, and each coalition (robots on one task) joined by lines. `draw_map` is the map alone;
`world.trajectories` draws a run's tracks over it for `muster report`.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from missions.model import Mission  # noqa: E402
from protocol.messages import WorldState  # noqa: E402

IDLE_COLOUR = "#9e9e9e"
_PALETTE = plt.get_cmap("tab20").colors


def task_colour(task: str, mission: Mission | None = None) -> tuple[float, float, float] | str:
    """A stable colour per task: by its index in the mission when given (distinct colours for
    the first 20 tasks), else by a hash of its id; grey for no task."""
    if not task:
        return IDLE_COLOUR
    if mission is not None and task in mission.task_by_id:
        return _PALETTE[mission.tasks.index(mission.task_by_id[task]) % len(_PALETTE)]
    return _PALETTE[zlib.crc32(task.encode()) % len(_PALETTE)]


def _figure(mission: Mission, title: str) -> tuple[Figure, object]:
    a = mission.arena
    scale = 8.0 / max(a.width, a.height)
    fig = plt.figure(figsize=(max(3.0, a.width * scale) + 0.4, max(3.0, a.height * scale) + 0.6),
                     dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    ax.set_xlim(-0.2, a.width + 0.2)
    ax.set_ylim(-0.2, a.height + 0.2)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)
    draw_map(ax, mission)
    return fig, ax


def draw_map(ax: Axes, mission: Mission) -> None:
    """The mission's fixed world on `ax`: arena walls, zones, obstacles, chargers, inspection
    points and dwell places (each zone's patch has gid "zone:<id>", each obstacle "obstacle")."""
    a = mission.arena
    ax.add_patch(patches.Rectangle((0, 0), a.width, a.height, fill=False, lw=1.5, ec="black"))
    for z in a.zones:
        r = z.rect
        ax.add_patch(patches.Rectangle((r.xmin, r.ymin), r.xmax - r.xmin, r.ymax - r.ymin,
                                       fc="#c8e6c9", ec="#388e3c", lw=0.8, alpha=0.6,
                                       gid=f"zone:{z.id}"))
        ax.text(r.xmin + 0.1, r.ymax - 0.1, z.id, fontsize=6, va="top", color="#1b5e20")
    for o in a.obstacles:
        ax.add_patch(patches.Rectangle((o.xmin, o.ymin), o.xmax - o.xmin, o.ymax - o.ymin,
                                       fc="#424242", ec="black", gid="obstacle"))
    for c in a.chargers:
        ax.plot(*c.pos, marker="P", ms=8, color="#f9a825", mec="black", mew=0.5)
    for t in mission.tasks:
        if t.type == "inspect":
            xs = [p[0] for p in t.points]
            ys = [p[1] for p in t.points]
            ax.plot(xs, ys, "x", color=task_colour(t.id, mission), ms=6, mew=1.5)
        elif t.type == "dwell" and t.location is not None:
            ax.plot(*t.location, marker="o", ms=10, mfc="none", mec=task_colour(t.id, mission),
                    mew=1.2)


def box_patch(x: float, y: float, theta: float, size: tuple[float, float],
              **style) -> patches.Rectangle:
    """A box of `size` (w, h) centred on (x, y), turned by theta (rad)."""
    w, h = size
    c, s = math.cos(theta), math.sin(theta)
    return patches.Rectangle((x - (c * w - s * h) / 2.0, y - (s * w + c * h) / 2.0), w, h,
                             angle=math.degrees(theta), **style)


def render_frame(mission: Mission, state: WorldState, path: str | Path,
                 task_states: Mapping[str, str] | None = None) -> Path:
    """Write one PNG of `state` to `path`; returns the path.

    task_states (task id -> state) is shown in the title as achieved/total when given.
    """
    done = ""
    if task_states is not None:
        n = sum(1 for s in task_states.values() if s == "achieved")
        done = f"   {n}/{len(task_states)} tasks achieved"
    fig, ax = _figure(mission, f"{mission.id}   t = {state.time:.1f} s{done}")
    sizes = {b.id: b.size for b in mission.boxes}
    radii = {it.id: it.radius for it in mission.items}
    for o in state.objects:
        if o.id in sizes:
            ax.add_patch(box_patch(o.x, o.y, o.theta, sizes[o.id], fc="#a1887f", ec="#4e342e",
                                   lw=0.8))
            ax.text(o.x, o.y, o.id, fontsize=5, ha="center", va="center")
        else:
            ax.add_patch(patches.Circle((o.x, o.y), radii.get(o.id, 0.1), fc="#ffb300",
                                        ec="black", lw=0.5, zorder=4))
    teams: dict[str, list[tuple[float, float]]] = {}
    for r in state.robots:
        rad = mission.robot_type(r.id).radius if r.id in mission.robot_by_id else 0.25
        col = task_colour(r.task, mission)
        ax.add_patch(patches.Circle((r.x, r.y), rad, fc=col, ec="red" if r.stopped else "black",
                                    lw=1.5 if r.stopped else 0.6, zorder=3))
        ax.plot([r.x, r.x + rad * math.cos(r.theta)], [r.y, r.y + rad * math.sin(r.theta)],
                color="black", lw=0.6, zorder=3)
        ax.text(r.x, r.y + rad + 0.1, r.id, fontsize=5, ha="center", zorder=5)
        if r.task:
            teams.setdefault(r.task, []).append((r.x, r.y))
    where = {o.id: (o.x, o.y) for o in state.objects}
    for task, pts in teams.items():
        if len(pts) < 2:
            continue
        # A coalition: spokes from each member to what it works on (its object, its place,
        # else the members' centroid), dashed in the task's colour.
        hub = _anchor(mission, task, where) or (sum(p[0] for p in pts) / len(pts),
                                                sum(p[1] for p in pts) / len(pts))
        for x, y in pts:
            ax.plot([x, hub[0]], [y, hub[1]], color=task_colour(task, mission), lw=1.2,
                    ls="--", zorder=2.5)
    return _save(fig, path)


def _anchor(mission: Mission, task_id: str, where: Mapping[str, tuple[float, float]]):
    t = mission.task_by_id.get(task_id)
    if t is None:
        return None
    if t.object and t.object in where:
        return where[t.object]
    return t.location


def _save(fig: Figure, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, bbox_inches="tight")
    plt.close(fig)
    return p


class FrameWriter:
    """Writes frame-<sim ms>.png files into `out` (for `muster world --snapshot-every`)."""

    def __init__(self, mission: Mission, out: str | Path):
        self.mission, self.out = mission, Path(out)
        self.written: list[Path] = []

    def __call__(self, sim) -> None:
        states = {b.task: b.state for b in sim.tasks.beliefs()}
        path = self.out / f"frame-{int(round(sim.time * 1000)):09d}.png"
        self.written.append(render_frame(self.mission, sim.state(), path, states))

"""The run's Gantt chart (matplotlib, Agg): one row per robot, from the run's start to its end
(`monitor.timeline` says what is on it).

Executing bars are coloured by task, hatched for coalitions of several robots (joined by a
vertical line at their start), edged red when the coalition was interrupted, and labelled with
the task and its team when the label fits the bar at the figure's scale; forming time is a thin
light bar. Stalls are shaded across all rows; hand-overs of freed tasks are arrows from the
robot that freed the task to the one that took it; kills ✖, deaths seen |, revives ▲ and
give-ups ▼ are marked on the robot's row; the run's end is a vertical line.
`build_gantt` returns the Figure (tests inspect its artists); `plot_gantt` writes the PNG.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

from missions.model import Mission  # noqa: E402

from .events import Event  # noqa: E402
from .timeline import Bar, Timeline, timeline  # noqa: E402

_PALETTE = plt.get_cmap("tab20").colors
_WIDTH_IN = 12.0
_ROW_IN = 0.34
_MARGINS_IN = (1.0, 0.3, 0.45, 1.1)  # left, right, top, bottom (the legend goes below)
_STALL = "#e57373"
_HANDOVER = "#8e24aa"
_REVIVE = "#2e7d32"
_GAVE_UP = "#ef6c00"
_LABEL_PAD_PX = 6.0


def _colour(task: str, mission: Mission):
    if task in mission.task_by_id:
        return _PALETTE[mission.tasks.index(mission.task_by_id[task]) % len(_PALETTE)]
    return _PALETTE[zlib.crc32(task.encode()) % len(_PALETTE)]


def build_gantt(events: list[Event], mission: Mission, stall_bound: float = 0.0,
                title: str = "", reason: str = "") -> Figure:
    """The Gantt chart of `events` as a Figure; spans of `stall_bound` sim s or more without a
    task started or achieved are shaded (0: no shading). `reason`: why the run ended, when the
    log's own run_end does not say (the monitor stopped by the launcher only knows that)."""
    tl = timeline(events, stall_bound)
    robots = [r.id for r in mission.robots]
    row = {r: i for i, r in enumerate(robots)}
    fig, ax = _canvas(len(robots))
    end = max(tl.end, 1e-9)
    ax.set_xlim(0, end * 1.02)
    ax.set_ylim(len(robots) - 0.5, -0.5)
    _stalls(ax, tl, len(robots))
    bars = [b for b in tl.bars if b.robot in row]
    for b in bars:
        _bar(ax, b, row[b.robot], _colour(b.task, mission), end)
    _coalition_lines(ax, bars, row)
    _labels(fig, ax, [b for b in bars if b.executing], row, mission)
    _handovers(ax, tl, row)
    _marks(ax, tl, row)
    ax.axvline(tl.end, color="black", lw=1.0, gid="run-end")
    ax.set_yticks(range(len(robots)), robots, fontsize=7)
    ax.set_xlabel("sim time (s)", fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(axis="x", lw=0.3, alpha=0.5)
    ended = (reason or tl.reason).split(":")[0] or "log ends"
    ax.set_title(title or f"{mission.id}: tasks per robot (run end {tl.end:.1f} s, {ended})",
                 fontsize=9)
    _legend(ax, stall_bound)
    return fig


def plot_gantt(events: list[Event], mission: Mission, path: str | Path, title: str = "",
               stall_bound: float = 0.0, reason: str = "") -> Path:
    """Write the Gantt chart of `events` to `path` (PNG); returns the path."""
    fig = build_gantt(events, mission, stall_bound, title, reason)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)  # the layout is fixed in inches: no cropping, a known size
    plt.close(fig)
    return p


def _canvas(n_rows: int) -> tuple[Figure, Axes]:
    # Fixed margins in inches, so the data-to-pixel scale is known before drawing: labels are
    # kept only where they fit, and that is measured against this scale.
    left, right, top, bottom = _MARGINS_IN
    height = max(2.5, _ROW_IN * n_rows + top + bottom)
    fig = plt.figure(figsize=(_WIDTH_IN, height), dpi=100)
    ax = fig.add_axes((left / _WIDTH_IN, bottom / height, 1 - (left + right) / _WIDTH_IN,
                       1 - (top + bottom) / height))
    return fig, ax


def _stalls(ax: Axes, tl: Timeline, n_rows: int) -> None:
    for a, b in tl.stalls:
        ax.add_patch(Rectangle((a, -0.5), b - a, n_rows, fc=_STALL, alpha=0.18, lw=0,
                               zorder=0, gid="stall"))
        ax.text((a + b) / 2, -0.45, f"stalled {b - a:.0f} s", ha="center", va="top",
                fontsize=7, color="#b71c1c", zorder=5)


def _bar(ax: Axes, b: Bar, y: int, col, end: float) -> None:
    if not b.executing:
        ax.barh(y, b.end - b.start, left=b.start, height=0.25, color=col, alpha=0.35, lw=0)
        return
    ax.barh(y, max(b.end - b.start, end * 0.002), left=b.start, height=0.7, color=col,
            edgecolor="red" if b.outcome == "interrupted" else "black", lw=0.6,
            hatch="//" if len(b.team) > 1 else None)


def _coalition_lines(ax: Axes, bars: list[Bar], row: dict[str, int]) -> None:
    starts: dict[tuple[str, float], list[int]] = {}
    for b in bars:
        if b.executing and len(b.team) > 1:
            starts.setdefault((b.auction_id, b.start), []).append(row[b.robot])
    for (_, t), ys in starts.items():
        if len(ys) > 1:
            ax.plot([t, t], [min(ys), max(ys)], color="black", lw=1.2)


def _labels(fig: Figure, ax: Axes, bars: list[Bar], row: dict[str, int],
            mission: Mission) -> None:
    """On each executing bar the longest label that fits it: task and team, else the task."""
    renderer = fig.canvas.get_renderer()
    for b in bars:
        x0 = ax.transData.transform((b.start, 0))[0]
        x1 = ax.transData.transform((b.end, 0))[0]
        room = x1 - x0 - _LABEL_PAD_PX
        texts = [b.task] if len(b.team) < 2 else [f"{b.task} ({'+'.join(b.team)})", b.task]
        dark = sum(to_rgb(_colour(b.task, mission))) / 3 < 0.45
        for s in texts:
            t = ax.text((b.start + b.end) / 2, row[b.robot], s, ha="center", va="center",
                        fontsize=6, color="white" if dark else "black", clip_on=True,
                        gid="label", bbox=dict(fc=_colour(b.task, mission), lw=0, pad=0.4))
            if t.get_window_extent(renderer).width <= room:
                break
            t.remove()


def _handovers(ax: Axes, tl: Timeline, row: dict[str, int]) -> None:
    for h in tl.handovers:
        if h.dst not in row:
            continue
        src_y = row[h.src] if h.src in row else row[h.dst]
        ax.annotate("", xy=(h.dst_t, row[h.dst]), xytext=(h.src_t, src_y), gid="reassign",
                    arrowprops=dict(arrowstyle="-|>", color=_HANDOVER, lw=1.3, shrinkA=0,
                                    shrinkB=0, connectionstyle="arc3,rad=-0.2"), zorder=6)


_MARK_STYLE = {  # kind -> (marker, colour, size, legend label)
    "killed": ("X", "red", 10, "killed"),
    "dead": ("|", "red", 14, "death seen"),
    "revived": ("^", _REVIVE, 8, "revived"),
    "gave_up": ("v", _GAVE_UP, 8, "gave up (no progress)"),
}


def _marks(ax: Axes, tl: Timeline, row: dict[str, int]) -> None:
    for m in tl.marks:
        if m.robot not in row:
            continue
        marker, col, ms, _ = _MARK_STYLE[m.kind]
        ax.plot(m.t, row[m.robot], marker=marker, color=col, ms=ms, mew=2 if m.kind == "dead"
                else 0.6, mec="white" if m.kind in ("revived", "gave_up") else col, ls="",
                zorder=7, gid=m.kind)
        if m.kind in ("killed", "dead"):
            ax.axvline(m.t, color="red", lw=0.6, ls=":" if m.kind == "killed" else "--",
                       alpha=0.6)


def _legend(ax: Axes, stall_bound: float) -> None:
    handles = [Patch(facecolor="white", edgecolor="black", hatch="//",
                     label="coalition (>1 robot)"),
               Patch(facecolor="grey", alpha=0.35, label="forming"),
               Patch(facecolor="white", edgecolor="red", label="interrupted"),
               Line2D([], [], color=_HANDOVER, marker=">", ms=5, label="reassigned to")]
    for kind in ("killed", "dead", "revived", "gave_up"):
        marker, col, ms, label = _MARK_STYLE[kind]
        handles.append(Line2D([], [], color=col, marker=marker, ls="", label=label,
                              ms=min(ms, 8), mew=2 if kind == "dead" else 0.6))
    if stall_bound > 0:
        handles.append(Patch(facecolor=_STALL, alpha=0.3, label="stall: no task started or "
                             f"achieved for ≥ {stall_bound:.0f} s"))
    handles.append(Line2D([], [], color="black", lw=1.0, label="run end"))
    ax.legend(handles=handles, fontsize=6, loc="upper center", ncol=6, frameon=False,
              bbox_to_anchor=(0.5, -0.45 / (ax.get_figure().get_figheight() *
                                            ax.get_position().height)))

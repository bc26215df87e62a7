"""The run's Gantt chart (PNG, matplotlib Agg): one row per robot, a bar per task it executed,
coloured by task; coalitions of several robots joined by a vertical line at their start and
hatched; forming time (award to start) as a thin light bar; kills and deaths marked in red.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from missions.model import Mission  # noqa: E402

from .events import Event  # noqa: E402
from .metrics import intervals  # noqa: E402

_PALETTE = plt.get_cmap("tab20").colors
_BOOKKEEPING = ("run_end", "messages", "monitor_restart", "rejected")


def _colour(task: str, mission: Mission):
    if task in mission.task_by_id:
        return _PALETTE[mission.tasks.index(mission.task_by_id[task]) % len(_PALETTE)]
    return _PALETTE[zlib.crc32(task.encode()) % len(_PALETTE)]


def plot_gantt(events: list[Event], mission: Mission, path: str | Path,
               title: str = "") -> Path:
    """Write the Gantt chart of `events` to `path` (PNG); returns the path."""
    robots = [r.id for r in mission.robots]
    row = {r: i for i, r in enumerate(robots)}
    # The chart ends with the last thing that happened (a stalled sim's run_end can be far off).
    end = max((e["t"] for e in events if e["kind"] not in _BOOKKEEPING), default=1.0) or 1.0
    deaths: dict[str, list[float]] = {}
    for e in events:
        if e["kind"] == "robot_dead":
            deaths.setdefault(e["robot"], []).append(e["t"])
    fig, ax = plt.subplots(figsize=(10, max(2.5, 0.32 * len(robots) + 1.4)), dpi=100)
    for iv in intervals(events):
        col = _colour(iv.task, mission)
        team = [r for r in iv.robots if r in row]
        hatch = "//" if len(team) > 1 else None
        for r in team:
            y = row[r]
            # A dead member's bar stops at its death, whatever its coalition believed.
            stop = min([iv.end, end] + [d for d in deaths.get(r, []) if d >= iv.start])
            if iv.awarded is not None and iv.awarded < iv.start:
                ax.barh(y, iv.start - iv.awarded, left=iv.awarded, height=0.25, color=col,
                        alpha=0.35, lw=0)
            ax.barh(y, max(stop - iv.start, end * 0.002), left=iv.start, height=0.7,
                    color=col, edgecolor="red" if iv.outcome == "interrupted" else "black",
                    lw=0.6, hatch=hatch)
            if stop - iv.start > end * 0.06:
                ax.text((iv.start + stop) / 2, y, iv.task, ha="center", va="center",
                        fontsize=6, clip_on=True)
        if len(team) > 1:
            ys = [row[r] for r in team]
            ax.plot([iv.start, iv.start], [min(ys), max(ys)], color="black", lw=1.2)
    for e in events:
        if e["kind"] in ("robot_killed", "robot_dead") and e["robot"] in row:
            killed = e["kind"] == "robot_killed"
            ax.plot(e["t"], row[e["robot"]], marker="X" if killed else "|", color="red",
                    ms=10 if killed else 14, mew=2)
            ax.axvline(e["t"], color="red", lw=0.6, ls=":" if killed else "--", alpha=0.6)
    ax.set_yticks(range(len(robots)), robots, fontsize=7)
    ax.set_ylim(len(robots) - 0.5, -0.5)
    ax.set_xlim(0, end * 1.02)
    ax.set_xlabel("sim time (s)", fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(axis="x", lw=0.3, alpha=0.5)
    ax.set_title(title or f"{mission.id}: tasks per robot", fontsize=9)
    ax.legend(handles=[Patch(facecolor="white", edgecolor="black", hatch="//",
                             label="coalition (>1 robot)"),
                       Patch(facecolor="grey", alpha=0.35, label="forming"),
                       Patch(facecolor="white", edgecolor="red", label="interrupted"),
                       Line2D([], [], color="red", marker="X", ls="", label="killed"),
                       Line2D([], [], color="red", marker="|", ls="", ms=10, mew=2,
                              label="death seen")],
              fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=5,
              frameon=False)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, bbox_inches="tight")
    plt.close(fig)
    return p

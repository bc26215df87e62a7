"""The mission picture as one rich renderable (`muster status`, and a run's last frame printed
after the interactive view closes): the header, then the tables of monitor.rows. The
interactive view (monitor.app) draws the same rows and the same header.

    from rich.console import Console
    Console().print(render(state))
"""

from __future__ import annotations

from rich.console import Group, RenderableType
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from .clocks import Clocks
from .rows import (COALITION_COLUMNS, EVENT_COLUMNS, RATE_COLUMNS, ROBOT_COLUMNS, TASK_COLUMNS,
                   Column, Frame, Row, coalition_rows, event_rows, rate_rows, robot_rows,
                   task_rows)
from .state import MissionState

MAX_TASK_ROWS = 24
MAX_ROBOT_ROWS = 24
MAX_FEED_ROWS = 12
ACHIEVED_LISTED = 6  # achieved tasks shown one per row; beyond, one summary row
WIDE = 120  # columns from which the tables go side by side and show every column


def render(state: MissionState, clocks: Clocks | None = None, width: int = 150) -> RenderableType:
    """The whole picture for a terminal `width` columns wide."""
    frame = Frame.of(state, clocks or Clocks(state.mission))
    wide = width >= WIDE
    tasks = table("tasks (DAG frontier: active)", TASK_COLUMNS,
                  fold_achieved(task_rows(frame)), MAX_TASK_ROWS, wide)
    robots = table("robots", ROBOT_COLUMNS, robot_rows(frame), MAX_ROBOT_ROWS, wide)
    coalitions = table("coalitions", COALITION_COLUMNS, coalition_rows(frame), MAX_TASK_ROWS,
                       wide, empty="none")
    rates = table(f"messages (rate over {state.rate_window:g} s)", RATE_COLUMNS,
                  rate_rows(frame), 20, wide)
    events = table("events", EVENT_COLUMNS, event_rows(frame)[-MAX_FEED_ROWS:], MAX_FEED_ROWS,
                   wide, empty="nothing yet")
    if not wide:
        return Group(header(frame), tasks, robots, coalitions, events)
    grid = Table.grid(expand=True, padding=(0, 1))  # (tasks and robots need the width)
    grid.add_column(ratio=5)
    grid.add_column(ratio=6)
    grid.add_row(Group(coalitions, rates), events)
    return Group(header(frame), tasks, robots, grid)


def header(frame: Frame, ended: str = "", paused: bool = False) -> RenderableType:
    return Panel(header_text(frame, ended, paused), padding=(0, 1))


def header_text(frame: Frame, ended: str = "", paused: bool = False) -> Text:
    """Two lines: mission, sim time, speed and progress; then counts (stalled in red)."""
    state = frame.state
    total = len(state.tasks)
    done = sum(1 for s in frame.states.values() if s == "achieved")
    alive = sum(1 for r in state.robots.values() if r.alive)
    speed = f" (x{state.speed:.1f})" if state.speed is not None else ""
    rejected = sum(state.rejected.values())
    stalled = len(frame.stalled)
    title = Text.assemble((f"muster · {state.mission.id}", "bold"),
                          f"   t = {state.sim_time:7.1f} s{speed}   ", progress_bar(done, total))
    if paused:
        title.append("   PAUSED", "bold black on yellow")
    stats = Text.assemble(
        (f"{done}/{total} tasks", "bold green" if done == total else "bold"),
        (f"   {stalled} stalled", "bold red") if stalled else "",
        f"   robots {alive}/{len(state.robots)} alive   deaths {len(state.observer.dead)}"
        f"   reallocations {state.observer.reallocations}"
        f"   messages {sum(state.messages.values())}",
        (f" ({rejected} rejected)" if rejected else "", "yellow"))
    out = Text("\n").join([title, stats])
    if ended:
        out.append("\n")
        out.append(ended, "bold green" if ended.startswith("run ended: achieved") else "bold red")
    return out


def progress_bar(done: int, total: int, width: int = 24) -> Text:
    """`[██████░░░░] 60%` as text (rich's ProgressBar draws nothing visible in a plain log)."""
    frac = done / total if total else 0.0
    full = int(round(frac * width))
    return Text.assemble("[", ("█" * full, "green"), ("░" * (width - full), "dim"),
                         f"] {frac * 100:3.0f}%")


def fold_achieved(rows: list[Row]) -> list[Row]:
    """Achieved tasks one per row while few; beyond, one summary row."""
    done = [r for r in rows if r.cells[0].plain == "achieved"]
    if len(done) <= ACHIEVED_LISTED:
        return rows
    ids = [r.key for r in done]
    summary = Row("achieved", (done[0].cells[0], f"{len(ids)} tasks", "",
                               Text(", ".join(ids[:12]) + (" ..." if len(ids) > 12 else ""),
                                    "dim"), "", "", ""), done[0].sort)
    return [r for r in rows if r not in done] + [summary]


def table(title: str, columns: tuple[Column, ...], rows: list[Row], limit: int, wide: bool,
          empty: str = "") -> Table:
    """A rich table of `rows` (at most `limit`, then a "+N more" row); narrow: fewer columns."""
    shown = [i for i, c in enumerate(columns) if wide or c.narrow]
    t = Table(title=title, title_justify="left", expand=True, show_edge=False, pad_edge=False)
    for i in shown:
        c = columns[i]
        t.add_column(c.name, no_wrap=c.width > 0, ratio=1 if c.width == 0 else None,
                     min_width=8 if c.width == 0 else None, overflow="ellipsis")
    for r in rows[:limit]:
        t.add_row(*(r.cells[i] for i in shown))
    if len(rows) > limit:
        t.add_row(Text(f"+{len(rows) - limit} more", "dim"), *([""] * (len(shown) - 1)))
    if not rows and empty:
        t.add_row(Text(empty, "dim"), *([""] * (len(shown) - 1)))
    return t

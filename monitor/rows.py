"""The live view's tables as rows of cells, one function per table: the interactive view
(monitor.app, Textual) and the one-shot print (monitor.view, rich) both draw from these, so they
say the same thing. A row has a key (task or robot id), its cells and a sort value per column.

Durations are sim seconds: "in state" is how long the task or robot has been in the state
shown, from monitor.clocks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from rich.text import Text

from .clocks import Clocks
from .idle import idle_reason
from .state import TASK_STATES

if TYPE_CHECKING:
    from .state import MissionState

STATE_STYLE = {"executing": "bold cyan", "forming": "yellow", "auctioned": "magenta",
               "active": "bold white", "waiting": "dim", "achieved": "green",
               "stalled": "bold red"}
FLAG_STYLE = {"death": "bold red", "realloc": "bold magenta", "achieved": "green",
              "warn": "yellow"}
FLAG_MARK = {"death": "✖ ", "realloc": "↻ ", "achieved": "✔ "}


@dataclass(frozen=True)
class Column:
    name: str
    width: int  # preferred width in characters (0: takes what is left)
    narrow: bool = True  # shown in an 80-column layout


@dataclass(frozen=True)
class Row:
    key: str
    cells: tuple[Any, ...]  # str or rich Text, one per column
    sort: tuple[Any, ...]  # one sort value per column

    def text(self) -> str:
        """The row as plain text (what a filter matches)."""
        return " ".join(c.plain if isinstance(c, Text) else str(c) for c in self.cells)


@dataclass
class Frame:
    """What every table of one frame needs, computed once."""

    state: "MissionState"
    clocks: Clocks
    states: dict[str, str]
    stalled: dict[str, float]

    @classmethod
    def of(cls, state: "MissionState", clocks: Clocks) -> "Frame":
        states = state.task_states()  # (once per frame: each is a scan of the coalitions)
        clocks.observe(state, states)
        return cls(state, clocks, states, clocks.stalled(state))


def duration(seconds: float | None) -> str:
    """`42s`, `3m05s`, `1h02m`: short enough for a narrow column."""
    if seconds is None:
        return "-"
    s = max(0, int(seconds))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


def _since(frame: Frame, at: float | None) -> float | None:
    return None if at is None else frame.state.sim_time - at


# ---------------------------------------------------------------------------------- tasks
TASK_COLUMNS = (Column("state", 9), Column("task", 10), Column("type", 7, narrow=False),
                Column("who / waits on", 0), Column("progress", 8), Column("in state", 8),
                Column("note", 18, narrow=False))


def task_rows(frame: Frame) -> list[Row]:
    st = frame.state
    order = {s: i for i, s in enumerate(TASK_STATES)}
    rows = []
    for tid, ti in st.tasks.items():
        s = frame.states[tid]
        stalled = tid in frame.stalled
        shown = "stalled" if stalled else s
        in_state = _since(frame, frame.clocks.task_since(tid))
        rows.append(Row(tid, (Text(shown, STATE_STYLE[shown]), tid, ti.type, _who(st, tid, s),
                              _progress(st, tid, s), duration(in_state),
                              _task_note(frame, tid, s)),
                        (-1 if stalled else order[s], tid, ti.type, "", ti.progress,
                         -(in_state or 0.0), "")))
    rows.sort(key=lambda r: r.sort[:2])
    return rows


def _who(state: "MissionState", tid: str, st: str) -> Text:
    ti = state.tasks[tid]
    if st in ("executing", "forming", "achieved"):
        live = state.coalitions_of(tid)
        if live:
            c = live[-1]
            members = [f"{r}{'✓' if r in c.ready else ''}" for r in sorted(c.members)]
            return Text(f"{', '.join(members)} ({len(c.members)}/{ti.reqno})")
        return Text("")
    if st == "auctioned":
        if ti.auction:
            return Text(f"auction by {ti.auctioneer}")
        return Text("intent: " + ", ".join(sorted(ti.intents)))
    if st == "waiting":
        return Text("waits on " + ", ".join(state.waits_on(tid)), "dim")
    return Text(f"needs {ti.reqno}")


def _progress(state: "MissionState", tid: str, st: str) -> str:
    ti = state.tasks[tid]
    if st == "achieved":
        return f"@{ti.end:.1f}s" if ti.end is not None else "done"
    if st == "executing":
        return f"{ti.progress * 100:3.0f}%"
    return ""


def _task_note(frame: Frame, tid: str, st: str) -> Text:
    if tid in frame.stalled:
        return Text(f"no progress {duration(frame.stalled[tid])}", "bold red")
    ti = frame.state.tasks[tid]
    if st == "executing" and ti.world == "blocked":
        return Text(f"blocked: {ti.detail}", "yellow")
    quiet = frame.clocks.without_progress(tid, frame.state.sim_time)
    if quiet is not None and quiet >= 10.0:
        return Text(f"no progress {duration(quiet)}", "yellow")
    return Text("")


# ---------------------------------------------------------------------------------- robots
ROBOT_COLUMNS = (Column("robot", 6), Column("type", 8, narrow=False), Column("state", 10),
                 Column("for", 6), Column("task (role)", 0), Column("battery", 7),
                 Column("heard", 6, narrow=False), Column("why idle", 0))


def robot_rows(frame: Frame) -> list[Row]:
    st = frame.state
    rows = []
    for i, (rid, r) in enumerate(st.robots.items()):
        if r.alive is False:
            state = Text("killed" if r.killed else "dead", "bold red")
        elif r.alive is None:
            state = Text("?", "dim")
        else:
            state = Text(r.state or "-", "red" if r.stopped else "")
        task = f"{r.task} ({r.role})" if r.task and r.role >= 0 else r.task or "-"
        if r.alive is False:
            task = "-"  # (its last status named a task it no longer holds)
        pct = 100.0 * r.battery / r.capacity if r.capacity > 0 else 0.0
        heard = st.wall - r.last_heard if r.last_heard is not None else None
        in_state = _since(frame, frame.clocks.robot_since(rid))
        why = idle_reason(st, rid, frame.states)
        rows.append(Row(rid, (rid, r.type, state, duration(in_state), task,
                              Text(f"{pct:3.0f}%", "red" if pct < 20 else ""),
                              "-" if heard is None else f"{heard:.1f}s",
                              Text("" if why == "dead" else why)),
                        (i, r.type, state.plain, -(in_state or 0.0), task, pct,
                         heard if heard is not None else 1e9, why)))
    return rows


# ------------------------------------------------------------------------------ coalitions
COALITION_COLUMNS = (Column("task", 10), Column("state", 8), Column("leader", 6),
                     Column("members (✓ ready)", 0), Column("for", 7))


def coalition_rows(frame: Frame) -> list[Row]:
    st = frame.state
    rows = []
    for c in st.coalitions:
        state = Text("working", "bold cyan") if c.executing else Text("forming", "yellow")
        members = ", ".join(f"{r}{'✓' if r in c.ready else ''}" for r in sorted(c.members))
        age = st.sim_time - c.since
        rows.append(Row(c.auction_id, (c.task, state, c.leader, members or "-",
                                       duration(age)),
                        (c.task, state.plain, c.leader, members, -age)))
    return rows


# ---------------------------------------------------------------------------------- events
EVENT_COLUMNS = (Column("t (s)", 7), Column("event", 0))


def event_rows(frame: Frame) -> list[Row]:
    rows = []
    for i, it in enumerate(frame.state.feed):
        style = FLAG_STYLE.get(it.flag or "", "")
        rows.append(Row(str(i), (f"{it.t:.1f}", Text(FLAG_MARK.get(it.flag or "", "") + it.text,
                                                     style)), (it.t, it.text)))
    return rows


# ---------------------------------------------------------------------------------- rates
RATE_COLUMNS = (Column("type", 12), Column("msg/s", 7), Column("total", 8))


def rate_rows(frame: Frame) -> list[Row]:
    st = frame.state
    rates = st.rates()
    rows = [Row(typ, (typ, f"{rates.get(typ, 0.0):.1f}", str(st.messages.get(typ, 0))),
                (typ, rates.get(typ, 0.0), st.messages.get(typ, 0)))
            for typ in sorted(set(st.messages) | set(rates))]
    for reason, n in sorted(st.rejected.items()):
        rows.append(Row(f"rejected:{reason}", (Text(f"rejected: {reason}", "yellow"), "",
                                               Text(str(n), "yellow")), (reason, 0.0, n)))
    return rows

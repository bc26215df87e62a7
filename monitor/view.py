"""The live terminal view (`muster watch`, `muster status`, the launcher's display): a pure
function of the reducer's state (monitor.state) to a rich renderable. It never blocks on I/O;
the caller refreshes it (rich.live.Live) several times a second.

    from rich.console import Console
    Console().print(render(state))
"""

from __future__ import annotations

from rich.console import Group, RenderableType
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from .state import TASK_STATES, MissionState

MAX_TASK_ROWS = 24
MAX_ROBOT_ROWS = 24
MAX_FEED_ROWS = 12
ACHIEVED_LISTED = 6  # achieved tasks shown one per row; beyond, one summary row

STATE_STYLE = {"executing": "bold cyan", "forming": "yellow", "auctioned": "magenta",
               "active": "bold white", "waiting": "dim", "achieved": "green"}
FLAG_STYLE = {"death": "bold red", "realloc": "bold magenta", "achieved": "green",
              "warn": "yellow"}


def render(state: MissionState) -> RenderableType:
    """The whole view: header with progress, tasks, robots, coalitions, message rates, feed."""
    grid = Table.grid(expand=True, padding=(0, 1))
    grid.add_column(ratio=6)
    grid.add_column(ratio=5)
    grid.add_row(tasks_table(state), robots_table(state))
    grid.add_row(Group(coalitions_table(state), rates_table(state)), feed_table(state))
    return Group(header(state), grid)


def header(state: MissionState) -> RenderableType:
    total, done = len(state.tasks), state.achieved
    alive = sum(1 for r in state.robots.values() if r.alive)
    speed = f" (x{state.speed:g})" if state.speed is not None else ""
    rejected = sum(state.rejected.values())
    stats = Text.assemble(
        (f"{done}/{total} tasks", "bold green" if done == total else "bold"),
        f"   robots {alive}/{len(state.robots)} alive   messages {sum(state.messages.values())}",
        (f" ({rejected} rejected)" if rejected else "", "yellow"),
        f"   reallocations {state.observer.reallocations}")
    title = Text.assemble((f"muster · {state.mission.id}", "bold"),
                          f"   t = {state.sim_time:7.1f} s{speed}   ", progress_bar(done, total))
    line = Group(title, stats)
    return Panel(line, padding=(0, 1))


def progress_bar(done: int, total: int, width: int = 24) -> Text:
    """`[██████░░░░] 60%` as text (rich's ProgressBar draws nothing visible in a plain log)."""
    frac = done / total if total else 0.0
    full = int(round(frac * width))
    return Text.assemble("[", ("█" * full, "green"), ("░" * (width - full), "dim"),
                         f"] {frac * 100:3.0f}%")


def tasks_table(state: MissionState) -> Table:
    t = Table(title="tasks (DAG frontier: active)", title_justify="left", expand=True,
              show_edge=False, pad_edge=False)
    for col, kw in (("state", {"no_wrap": True}), ("task", {"no_wrap": True}),
                    ("type", {}), ("who / waits on", {"ratio": 1, "min_width": 14}),
                    ("progress", {})):
        t.add_column(col, **kw)
    by_state: dict[str, list[str]] = {s: [] for s in TASK_STATES}
    for tid in state.tasks:
        by_state[state.task_state(tid)].append(tid)
    rows = 0
    for st in TASK_STATES:
        ids = by_state[st]
        if st == "achieved" and len(ids) > ACHIEVED_LISTED:
            t.add_row(Text(st, STATE_STYLE[st]), f"{len(ids)} tasks", "",
                      Text(", ".join(ids[:12]) + (" ..." if len(ids) > 12 else ""), "dim"), "")
            continue
        for tid in ids:
            if rows >= MAX_TASK_ROWS:
                break
            rows += 1
            t.add_row(Text(st, STATE_STYLE[st]), tid, state.tasks[tid].type,
                      _who(state, tid, st), _progress(state, tid, st))
    hidden = sum(len(v) for k, v in by_state.items()
                 if not (k == "achieved" and len(v) > ACHIEVED_LISTED)) - rows
    if hidden > 0:
        t.add_row("", Text(f"+{hidden} more", "dim"), "", "", "")
    return t


def _who(state: MissionState, tid: str, st: str) -> Text:
    ti = state.tasks[tid]
    if st in ("executing", "forming", "achieved"):
        live = state.coalitions_of(tid)
        if live:
            c = live[-1]
            members = [f"{r}{'✓' if r in c.ready else ''}" for r in sorted(c.members)]
            return Text(f"{', '.join(members)}  ({len(c.members)}/{ti.reqno})")
        return Text("")
    if st == "auctioned":
        if ti.auction:
            return Text(f"auction by {ti.auctioneer}")
        return Text("intent: " + ", ".join(sorted(ti.intents)))
    if st == "waiting":
        return Text("waits on " + ", ".join(state.waits_on(tid)), "dim")
    return Text(f"needs {ti.reqno}")


def _progress(state: MissionState, tid: str, st: str) -> str:
    ti = state.tasks[tid]
    if st == "achieved":
        return f"done @ {ti.end:.1f}s" if ti.end is not None else "done"
    if st == "executing":
        return f"{ti.progress * 100:3.0f}%" + (f" since {ti.start:.1f}s"
                                               if ti.start is not None else "")
    return ""


def robots_table(state: MissionState) -> Table:
    t = Table(title="robots", title_justify="left", expand=True, show_edge=False,
              pad_edge=False)
    for col in ("robot", "capabilities", "alive", "state", "task (role)", "battery", "heard"):
        t.add_column(col, no_wrap=col != "capabilities",
                     min_width=10 if col == "capabilities" else None)
    for i, r in enumerate(state.robots.values()):
        if i >= MAX_ROBOT_ROWS:
            t.add_row(Text(f"+{len(state.robots) - i} more", "dim"), "", "", "", "", "", "")
            break
        alive = Text("dead", "bold red") if r.alive is False else (
            Text("alive", "green") if r.alive else Text("?", "dim"))
        task = f"{r.task} ({r.role})" if r.task and r.role >= 0 else r.task or "-"
        pct = 100.0 * r.battery / r.capacity if r.capacity > 0 else 0.0
        heard = f"{state.wall - r.last_heard:.1f}s" if r.last_heard is not None else "-"
        t.add_row(r.id, " ".join(r.capabilities), alive,
                  Text(r.state or "-", "red" if r.stopped else ""), task,
                  Text(f"{pct:3.0f}%", "red" if pct < 20 else ""), heard)
    return t


def coalitions_table(state: MissionState) -> Table:
    t = Table(title="coalitions", title_justify="left", expand=True, show_edge=False,
              pad_edge=False)
    for col in ("task", "state", "leader", "members (✓ ready)", "since"):
        t.add_column(col, no_wrap=True)
    coalitions = state.coalitions
    for c in coalitions[:MAX_TASK_ROWS]:
        st = Text("working", "bold cyan") if c.executing else Text("forming", "yellow")
        members = ", ".join(f"{r}{'✓' if r in c.ready else ''}" for r in sorted(c.members))
        t.add_row(c.task, st, c.leader, members or "-", f"{c.since:.1f}s")
    if not coalitions:
        t.add_row(Text("none", "dim"), "", "", "", "")
    return t


def rates_table(state: MissionState) -> Table:
    t = Table(title=f"messages (rate over {state.rate_window:g} s)", title_justify="left",
              expand=True, show_edge=False, pad_edge=False)
    t.add_column("type", no_wrap=True)
    t.add_column("msg/s", justify="right")
    t.add_column("total", justify="right")
    rates = state.rates()
    for typ in sorted(set(state.messages) | set(rates)):
        t.add_row(typ, f"{rates.get(typ, 0.0):.1f}", str(state.messages.get(typ, 0)))
    for reason, n in sorted(state.rejected.items()):
        t.add_row(Text(f"rejected: {reason}", "yellow"), "", Text(str(n), "yellow"))
    return t


def feed_table(state: MissionState) -> Table:
    t = Table(title="events", title_justify="left", expand=True, show_edge=False,
              pad_edge=False)
    t.add_column("t (s)", justify="right", no_wrap=True)
    t.add_column("event", ratio=1)
    items = list(state.feed)[-MAX_FEED_ROWS:]
    for it in items:
        style = FLAG_STYLE.get(it.flag or "", "")
        mark = {"death": "✖ ", "realloc": "↻ ", "achieved": "✔ "}.get(it.flag or "", "")
        t.add_row(f"{it.t:.1f}", Text(mark + it.text, style))
    if not items:
        t.add_row("", Text("nothing yet", "dim"))
    return t

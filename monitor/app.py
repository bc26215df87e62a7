"""The interactive live view (`muster watch`, and `muster up` on a terminal): a Textual app over
the monitor's picture (monitor.state), fed by a `Source` that it polls from its own event
loop, so the reducer is only ever touched from one thread.

Keys, as in k9s and htop (`?` lists them): 1-5 show (or, wide, focus) the tasks, robots,
coalitions, events and messages tables; arrows and PgUp/PgDn move in a table (the events
table follows the newest line until you move up); `s` sorts by the next column, `r` reverses;
`/` filters the focused table (Enter keeps the filter, Esc clears it); Enter on a robot or a
task shows its details and the tail of its log; `m` the arena map; `p` pauses the display
(nothing is lost: the picture keeps up underneath); `q` or Ctrl-C leaves.

Layout: from WIDE_COLUMNS x WIDE_ROWS the tables sit side by side with every column and the
map docks to the right; in less (80 x 24 is the floor), one table at a time with the columns
that matter most, and the map takes the table's place.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from rich.text import Text
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Container, Vertical
from textual.css.query import NoMatches
from textual.screen import ModalScreen
from textual.widgets import DataTable, Input, Static

from .arena import arena_map
from .clocks import Clocks
from .rows import (COALITION_COLUMNS, EVENT_COLUMNS, RATE_COLUMNS, ROBOT_COLUMNS, TASK_COLUMNS,
                   Column, Frame, Row, coalition_rows, duration, event_rows, rate_rows,
                   robot_rows, task_rows)
from .state import MissionState
from .view import header_text

WIDE_COLUMNS, WIDE_ROWS = 150, 40
LOG_TAIL = 8  # log lines in a robot's or task's details


class Source(Protocol):
    """Where the picture comes from: a run being watched, or the launcher's own run."""

    state: MissionState

    def step(self, wait: float = 0.0) -> str | None:
        """Take in what arrived (waiting up to `wait` s); the run's end, once it ended."""

    def log_tail(self, name: str, lines: int) -> list[str]:
        """The last lines of a process's log (`name`: a robot id, "world", ...)."""

    def leave(self) -> None:
        """The person asked to leave."""


@dataclass
class Pane:
    id: str
    title: str
    columns: tuple[Column, ...]
    rows: object  # Callable[[Frame], list[Row]]
    sort: int = -1  # column index; -1: the table's own order
    reverse: bool = False
    filter: str = ""
    keys: list[str] = field(default_factory=list)  # row keys shown, in order
    shape: tuple = ()  # (wide,) the columns were built for


PANES = (
    Pane("tasks", "tasks", TASK_COLUMNS, task_rows),
    Pane("robots", "robots", ROBOT_COLUMNS, robot_rows),
    Pane("coalitions", "coalitions", COALITION_COLUMNS, coalition_rows),
    Pane("events", "events", EVENT_COLUMNS, event_rows),
    Pane("rates", "messages", RATE_COLUMNS, rate_rows),
)
HELP = (
    ("1-5", "tasks, robots, coalitions, events, messages (narrow: show; wide: focus)"),
    ("↑ ↓ PgUp PgDn", "move in the table (events: up stops following the newest)"),
    ("s / r", "sort by the next column / reverse the order"),
    ("/", "filter the table (Enter keeps it, Esc clears it)"),
    ("Enter", "details of the robot or task under the cursor, with its log's tail"),
    ("Esc", "close the details, clear the filter"),
    ("m", "the arena map (robots by type and state, boxes, items, zones)"),
    ("p", "pause the display (the picture keeps up underneath)"),
    ("?", "this help"),
    ("q, Ctrl-C", "leave"),
)


class HelpScreen(ModalScreen[None]):
    BINDINGS = [Binding("escape,q,question_mark", "dismiss", "close")]
    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > Static { width: auto; max-width: 96%; border: round $accent;
                          padding: 0 1; background: $panel; }
    """

    def compose(self) -> ComposeResult:
        text = Text("keys\n", "bold")
        for key, what in HELP:
            text.append(f"{key:>14}  ", "bold cyan")
            text.append(what + "\n")
        text.append("\nEsc, q or ? closes this", "dim")
        yield Static(text)


class MonitorApp(App[str]):
    """The live view. Its return value is the run's end ("" when the person left first)."""

    CSS = """
    Screen { layout: vertical; }
    #header { height: auto; padding: 0 1; background: $boost; }
    #tabs { height: 1; padding: 0 1; color: $text-muted; }
    #body { height: 1fr; }
    DataTable { height: 1fr; border: round $primary-background; }
    DataTable:focus { border: round $accent; }
    #map { border: round $primary-background; height: 1fr; }
    #detail { display: none; height: auto; max-height: 14; border: round $warning;
              padding: 0 1; }
    #filter { display: none; dock: bottom; }
    #footer { height: 1; padding: 0 1; background: $boost; color: $text-muted; }
    #body > *, #lower > * { display: none; }
    #body > .shown, #lower > .shown { display: block; }
    .wide #body { layout: grid; grid-size: 2 2; grid-rows: 3fr 2fr; }
    """
    BINDINGS = [
        Binding("q", "leave", "quit"), Binding("ctrl+c", "leave", "quit", priority=True),
        Binding("question_mark", "help", "help"), Binding("m", "toggle_map", "map"),
        Binding("p", "pause", "pause"), Binding("s", "sort", "sort"),
        Binding("r", "reverse", "reverse"), Binding("slash", "filter", "filter"),
        Binding("escape", "clear", "clear", show=False),
        *(Binding(str(i + 1), f"pane('{p.id}')", p.title, show=False)
          for i, p in enumerate(PANES)),
    ]

    def __init__(self, source: Source, *, refresh: float = 4.0, poll: float = 0.05,
                 linger: float = 1.5, duration: float | None = None) -> None:
        super().__init__()
        self.source = source
        self.clocks = Clocks(source.state.mission)
        self.panes = {p.id: Pane(p.id, p.title, p.columns, p.rows) for p in PANES}
        self.refresh_period, self.poll_period, self.linger = 1.0 / refresh, poll, linger
        self.current = "tasks"
        self.map_on = False
        self.paused = False
        self.ended = ""
        self.detail: tuple[str, str] | None = None  # ("robot" | "task", id)
        self.frame: Frame | None = None
        self._filtering: str | None = None  # pane whose filter the input edits
        self.duration = duration  # wall s after which the view closes by itself

    # ------------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        yield Static(id="header")
        yield Static(id="tabs")
        with Container(id="body"):
            yield self._table("tasks")
            yield self._table("robots")
            with Vertical(id="lower"):
                yield self._table("coalitions")
                yield self._table("rates")
                yield Static(id="map")
            yield self._table("events")
        yield Static(id="detail")
        yield Input(placeholder="filter: type to match any cell; Enter keeps, Esc clears",
                    id="filter")
        yield Static(Text("q quit  ? help  1-5 tables  / filter  s sort  r reverse  "
                          "Enter details  m map  p pause"), id="footer")

    def _table(self, pane: str) -> DataTable:
        t = DataTable(id=pane, cursor_type="row", zebra_stripes=True)
        t.border_title = self.panes[pane].title
        return t

    @property
    def wide(self) -> bool:
        return self.size.width >= WIDE_COLUMNS and self.size.height >= WIDE_ROWS

    def on_mount(self) -> None:
        self.set_interval(self.poll_period, self._poll)
        self.set_interval(self.refresh_period, self.draw)
        if self.duration is not None:
            self.set_timer(self.duration, lambda: self.exit(self.ended))
        self._layout()
        self.query_one("#tasks", DataTable).focus()
        self._mounted = True
        self.draw()

    def on_resize(self) -> None:
        if self._mounted:  # (a resize can come before the widgets are there)
            self._layout()
            self.draw()

    def _layout(self) -> None:
        wide = self.wide
        self.set_class(wide, "wide")
        self.set_class(not wide, "narrow")
        for pid in self.panes:
            if wide:  # (the map takes the place of the coalitions and messages)
                shown = not (self.map_on and pid in ("coalitions", "rates"))
            else:
                shown = pid == self.current and not self.map_on
            self.query_one(f"#{pid}").set_class(shown, "shown")
        self.query_one("#map").set_class(self.map_on, "shown")
        self.query_one("#lower").set_class(
            wide or self.map_on or self.current in ("coalitions", "rates"), "shown")

    # ------------------------------------------------------------------ the loop
    def _poll(self) -> None:
        if self.ended:
            return
        ended = self.source.step()
        if ended:
            self.ended = ended
            self.paused = False
            self.draw()
            self.set_timer(self.linger, lambda: self.exit(ended))

    def draw(self) -> None:
        """One frame: the header always; the tables and the map unless paused."""
        try:
            self._draw()
        except NoMatches:  # (a timer that fires while the app shuts its screen down)
            pass

    def _draw(self) -> None:
        if self.frame is None or not self.paused:
            self.frame = Frame.of(self.source.state, self.clocks)
        frame = self.frame
        self.query_one("#header", Static).update(header_text(frame, self.ended, self.paused))
        self.query_one("#tabs", Static).update(self._tabs())
        if self.paused and self.frame is not None and self._drawn:
            return
        for pane in self.panes.values():
            self._fill(pane, frame)
        if self.map_on:
            self._draw_map(frame)
        if self.detail is not None:
            self.query_one("#detail", Static).update(self._detail_text(frame))
        self._drawn = True

    _drawn = False
    _mounted = False

    def _tabs(self) -> Text:
        out = Text()
        for i, p in enumerate(PANES):
            pane = self.panes[p.id]
            on = (p.id == self.current) and (self.wide or not self.map_on)
            label = f" {i + 1} {p.title}" + (f" /{pane.filter}" if pane.filter else "") + " "
            out.append(label, "bold reverse" if on else "")
        out.append(" m map ", "bold reverse" if self.map_on else "")
        return out

    def _fill(self, pane: Pane, frame: Frame) -> None:
        table = self.query_one(f"#{pane.id}", DataTable)
        wide = self.wide
        shown = [i for i, c in enumerate(pane.columns) if wide or c.narrow]
        if pane.shape != (wide,):
            table.clear(columns=True)
            for i in shown:
                c = pane.columns[i]
                table.add_column(c.name, width=c.width or None, key=str(i))
            pane.shape, pane.keys = (wide,), []
        rows = self.rows_of(pane, frame)
        keys = [r.key for r in rows]
        follow = pane.id == "events" and (not pane.keys or
                                          table.cursor_row >= len(pane.keys) - 1)
        at = pane.keys[table.cursor_row] if pane.keys and 0 <= table.cursor_row < len(
            pane.keys) else None
        table.clear()
        for r in rows:
            table.add_row(*(r.cells[i] for i in shown), key=r.key)
        pane.keys = keys
        if follow and keys:
            table.move_cursor(row=len(keys) - 1, animate=False)
        elif at in keys:
            table.move_cursor(row=keys.index(at), animate=False)
        sort = (f" · by {pane.columns[pane.sort].name}{' ↑' if pane.reverse else ' ↓'}"
                if pane.sort >= 0 else "")
        filt = f" · /{pane.filter} ({len(rows)})" if pane.filter else ""
        table.border_title = f"{pane.title}{sort}{filt}"

    @staticmethod
    def rows_of(pane: Pane, frame: Frame) -> list[Row]:
        """The pane's rows, filtered and sorted as the person asked."""
        rows = pane.rows(frame)
        if pane.filter:
            needle = pane.filter.lower()
            rows = [r for r in rows if needle in r.text().lower()]
        if pane.sort >= 0:
            rows = sorted(rows, key=lambda r: _sortable(r.sort[pane.sort]),
                          reverse=pane.reverse)
        elif pane.reverse:
            rows = rows[::-1]
        return rows

    def _draw_map(self, frame: Frame) -> None:
        m = self.query_one("#map", Static)
        cols = max(20, m.size.width - 2) if m.size.width else 60
        rows = max(6, m.size.height - 4) if m.size.height else 16
        selected = self.detail[1] if self.detail and self.detail[0] == "robot" else ""
        m.update(arena_map(frame.state, cols, rows, selected))
        m.border_title = "arena"

    # ------------------------------------------------------------------ details
    def on_data_table_row_selected(self, event: DataTable.RowSelected) -> None:
        pid = event.data_table.id
        key = event.row_key.value
        if pid == "robots":
            self.detail = ("robot", key)
        elif pid == "tasks" and key in self.source.state.tasks:
            self.detail = ("task", key)
        elif pid == "coalitions":
            c = next((c for c in self.source.state.coalitions if c.auction_id == key), None)
            self.detail = ("task", c.task) if c else None
        else:
            return
        panel = self.query_one("#detail", Static)
        panel.styles.display = "block"
        if self.frame is not None:
            panel.update(self._detail_text(self.frame))

    def _detail_text(self, frame: Frame) -> Text:
        kind, key = self.detail or ("", "")
        if kind == "robot":
            text = robot_detail(frame, key)
            name = key
        else:
            text = task_detail(frame, key)
            name = "world"
        tail = [ln for ln in self.source.log_tail(name, 200)
                if kind == "robot" or key in ln][-LOG_TAIL:]
        text.append(f"\nlog ({name}.log" + ("" if kind == "robot" else f", lines naming {key}")
                    + "):\n", "bold")
        text.append("\n".join(tail) if tail else "(nothing)", "dim")
        return text

    # ------------------------------------------------------------------ actions
    def action_leave(self) -> None:
        self.source.leave()
        self.exit(self.ended)

    def action_help(self) -> None:
        self.push_screen(HelpScreen())

    def action_toggle_map(self) -> None:
        self.map_on = not self.map_on
        self._layout()
        self.draw()

    def action_pause(self) -> None:
        self.paused = not self.paused
        self.draw()

    def action_pane(self, pane: str) -> None:
        self.current = pane
        if not self.wide:
            self.map_on = False
        self._layout()
        self.query_one(f"#{pane}", DataTable).focus()
        self.draw()

    def _focused_pane(self) -> Pane:
        f = self.focused
        return self.panes.get(f.id if f is not None else "", self.panes[self.current]) \
            if f is not None and f.id in self.panes else self.panes[self.current]

    def action_sort(self) -> None:
        pane = self._focused_pane()
        shown = [i for i, c in enumerate(pane.columns) if self.wide or c.narrow]
        nxt = [i for i in shown if i > pane.sort]
        pane.sort = nxt[0] if nxt else -1
        self.draw()

    def action_reverse(self) -> None:
        pane = self._focused_pane()
        pane.reverse = not pane.reverse
        self.draw()

    def action_filter(self) -> None:
        pane = self._focused_pane()
        self._filtering = pane.id
        box = self.query_one("#filter", Input)
        box.value = pane.filter
        box.styles.display = "block"
        box.focus()

    def on_input_changed(self, event: Input.Changed) -> None:
        if self._filtering is not None:
            self.panes[self._filtering].filter = event.value
            self.draw()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self._close_filter()

    def _close_filter(self) -> None:
        box = self.query_one("#filter", Input)
        box.styles.display = "none"
        pid, self._filtering = self._filtering, None
        if pid is not None:
            self.query_one(f"#{pid}", DataTable).focus()

    def action_clear(self) -> None:
        if self._filtering is not None:
            self.panes[self._filtering].filter = ""
            self._close_filter()
        elif self.detail is not None:
            self.detail = None
            self.query_one("#detail", Static).styles.display = "none"
        else:
            self._focused_pane().filter = ""
        self.draw()


def _sortable(value: object) -> tuple:
    """Sort values of mixed types (numbers before text, None last) without a TypeError."""
    if value is None:
        return (2, "")
    if isinstance(value, (int, float)):
        return (0, value)
    return (1, str(value))


def robot_detail(frame: Frame, robot: str) -> Text:
    from .idle import idle_reason

    st = frame.state
    r = st.robots[robot]
    since = frame.clocks.robot_since(robot)
    alive = "dead" if r.alive is False else "alive" if r.alive else "not heard from"
    text = Text.assemble((f"{robot}", "bold"), f"  {r.type} ({', '.join(r.capabilities)})  ",
                         (alive, "bold red" if r.alive is False else "green"))
    text.append(f"\nstate {r.state or '-'} for {duration(None if since is None else st.sim_time - since)}"
                f"   task {r.task or '-'}" + (f" (role {r.role})" if r.role >= 0 else "")
                + f"   at ({r.x:.1f}, {r.y:.1f})   battery {r.battery:.0f}/{r.capacity:.0f}"
                + (f"   carrying {r.carrying}" if r.carrying else ""))
    why = idle_reason(st, robot, frame.states)
    if why:
        text.append(f"\nwhy idle: {why}", "yellow")
    return text


def task_detail(frame: Frame, task: str) -> Text:
    st = frame.state
    ti = st.tasks[task]
    state = frame.states[task]
    since = frame.clocks.task_since(task)
    text = Text.assemble((task, "bold"), f"  {ti.type}, needs {ti.reqno}   ",
                         (state, "bold"), " for ",
                         duration(None if since is None else st.sim_time - since))
    if ti.deps:
        text.append("\ndepends on " + ", ".join(
            f"{d} ({frame.states[d]})" for d in ti.deps))
    live = st.coalitions_of(task)
    if live:
        c = live[-1]
        text.append(f"\ncoalition {c.auction_id}: leader {c.leader}, members "
                    + ", ".join(f"{m}{'✓' if m in c.ready else ''}" for m in sorted(c.members)))
    quiet = frame.clocks.without_progress(task, st.sim_time)
    if quiet is not None:
        members = tuple(frame.clocks.member(st, m) for m in sorted(live[-1].members)) \
            if live else ()
        bound = frame.clocks.bound(task, members)
        text.append(f"\nprogress {ti.progress * 100:.0f}%, none for {duration(quiet)} "
                    f"(stalled after {duration(bound)})",
                    "bold red" if task in frame.stalled else "")
    if ti.world == "blocked":
        text.append(f"\nthe world says: blocked ({ti.detail})", "yellow")
    lines = [f for f in st.feed if task in f.text][-4:]
    for f in lines:
        text.append(f"\n{f.t:7.1f}  {f.text}", "dim")
    return text


def screen_text(app: App) -> str:
    """The app's screen as plain text (headless tests, and the captures in closing notes)."""
    strips = app.screen._compositor.render_strips()
    return "\n".join(s.text.rstrip() for s in strips)

"""What `muster up` shows while a run goes on: progress lines, or the monitor's live view.

Headless (or without a terminal) it prints one line per wall second and one per achieved task:

    [up] t=  12.3 s  tasks  3/20  robots 8/8  (push-a achieved at 11.9)

On a terminal without --headless it shows the monitor's interactive view (`monitor.app` over
the pure reducer of `monitor.state`), fed from the launcher's own bus. That view's event loop
then drives the launcher: it calls one supervision step 20 times a second (`LiveApp.run`);
the launcher's notes go into the view's event feed; when the view closes, its last frame is
printed (`monitor.view`), so the terminal keeps it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from missions.model import Mission

from .run_logs import tail_lines
from .watch import RunWatch

Say = Callable[[str], None]


def say(line: str) -> None:
    print(line, flush=True)


class ProgressLines:
    """One line per second of wall time, and one per achieved task."""

    drives = False  # the launcher's own loop calls `update`

    def __init__(self, watch: RunWatch, out: Say = say, period: float = 1.0) -> None:
        self.watch, self.out, self.period = watch, out, period
        self._next = 0.0

    def start(self) -> None:
        pass

    def update(self) -> None:
        w = self.watch
        news, w.news = w.news, []
        wall = time.monotonic()
        if not news and wall < self._next:
            return
        self._next = wall + self.period
        n = len(w.mission.tasks)
        extra = "  (" + ", ".join(f"{t} achieved at {w.achieved[t]:.1f}" for t in news) + ")" \
            if news else ""
        self.out(f"[up] t={w.now():7.1f} s  tasks {len(w.achieved):2d}/{n}  robots "
                 f"{w.robots_alive()}/{len(w.mission.robots)}{extra}")

    def note(self, line: str) -> None:
        self.out(f"[up] {line}")

    def killed(self, robot: str) -> None:
        pass

    def stop(self) -> None:
        pass


class LiveApp:
    """The monitor's interactive view (monitor.app) over a monitor.state.MissionState fed by the
    launcher's own bus; its event loop drives the launcher's supervision (`run`), so the state
    is only ever touched from one thread."""

    drives = True

    def __init__(self, watch: RunWatch, state: Any, run_dir: Any) -> None:
        self.watch, self.state, self.run_dir = watch, state, run_dir
        self._step: Callable[[float], str | None] | None = None
        self._interrupt: Callable[[], None] | None = None
        self._reason = ""
        now = time.time()
        for node in sorted(watch.alive):  # who came up before the view did
            state.on_liveliness(node, True, now)
        if watch.world_state is not None:
            state.on_message(watch.world_state_env, now)
        watch.on_message.append(lambda t, key, env: state.on_message(env, time.time()))
        watch.on_liveness.append(lambda t, node, up: state.on_liveliness(node, up, time.time()))

    # ------------------------------------------------------------------ the app's Source
    def step(self, wait: float = 0.0) -> str | None:
        assert self._step is not None
        reason = self._step(wait)
        self.state.tick(time.time())
        if reason is None:
            return None
        self._reason = reason
        return f"run ended: {_ended(reason, self.watch)}"

    def log_tail(self, name: str, lines: int) -> list[str]:
        return tail_lines(self.run_dir.log(name), lines)

    def leave(self) -> None:
        assert self._interrupt is not None
        self._interrupt()

    # ------------------------------------------------------------------ the launcher's side
    def run(self, step: Callable[[float], str | None], interrupt: Callable[[], None],
            headless: bool = False) -> str:
        """Show the view until the run ends (its reason) or the person leaves ("interrupted")."""
        from monitor.app import MonitorApp

        self._step, self._interrupt = step, interrupt
        app = MonitorApp(self, linger=0.5)
        app.run(headless=headless)
        self._clocks = app.clocks
        return self._reason or "interrupted"

    def start(self) -> None:
        pass

    def update(self) -> None:
        self.watch.news.clear()

    def note(self, line: str) -> None:
        self.state.remark(f"[up] {line}")

    def killed(self, robot: str) -> None:
        self.state.killed(robot, time.time())

    def stop(self) -> None:
        """The view closed (its screen is gone): its last frame stays in the terminal."""
        from rich.console import Console

        from monitor.view import render

        console = Console()
        console.print(render(self.state, getattr(self, "_clocks", None), console.width))


def _ended(reason: str, watch: RunWatch) -> str:
    if reason == "achieved":
        return f"achieved in {watch.now():.1f} s"
    return reason


def make_progress(watch: RunWatch, mission: Mission, headless: bool,
                  run_dir: Any = None) -> "ProgressLines | LiveApp":
    """The live view on a terminal (unless headless), else progress lines."""
    if not headless and sys.stdout.isatty():
        from monitor.state import MissionState

        return LiveApp(watch, MissionState(mission), run_dir)
    return ProgressLines(watch)

"""What `muster up` shows while a run goes on: progress lines, or the monitor's live view.

Headless (or without a terminal) it prints one line per wall second and one per achieved task:

    [up] t=  12.3 s  tasks  3/20  robots 8/8  (push-a achieved at 11.9)

On a terminal without --headless it shows the monitor's live view (`monitor.view`, rendering
the pure reducer of `monitor.state`), fed from the launcher's own bus; without those modules it
falls back to the progress lines.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from missions.model import Mission

from .watch import RunWatch

Say = Callable[[str], None]


def say(line: str) -> None:
    print(line, flush=True)


class ProgressLines:
    """One line per second of wall time, and one per achieved task."""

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


class LiveView:
    """The monitor's live view (monitor.view.render over a monitor.state.MissionState) in a
    rich Live display, the reducer fed by the launcher's own bus."""

    def __init__(self, watch: RunWatch, state: Any, render: Callable[[Any], Any]) -> None:
        from rich.console import Console
        from rich.live import Live

        self.watch, self.state, self.render = watch, state, render
        self.console = Console()
        self.live = Live(console=self.console, refresh_per_second=4, transient=False,
                         auto_refresh=False)
        self._next = 0.0
        now = time.time()
        for node in sorted(watch.alive):  # who came up before the view did
            state.on_liveliness(node, True, now)
        if watch.world_state is not None:
            state.on_message(watch.world_state_env, now)
        watch.on_message.append(lambda t, key, env: state.on_message(env, time.time()))
        watch.on_liveness.append(lambda t, node, up: state.on_liveliness(node, up, time.time()))

    def start(self) -> None:
        self.live.start()

    def update(self) -> None:
        self.watch.news.clear()
        wall = time.monotonic()
        if wall >= self._next:  # 4 frames a second is plenty, and cheap
            self._next = wall + 0.25
            self.state.tick(time.time())
            self.live.update(self.render(self.state), refresh=True)

    def note(self, line: str) -> None:
        self.live.console.print(f"[up] {line}")

    def killed(self, robot: str) -> None:
        self.state.killed(robot, time.time())

    def stop(self) -> None:
        self.live.update(self.render(self.state), refresh=True)
        self.live.stop()


def make_progress(watch: RunWatch, mission: Mission, headless: bool) -> "ProgressLines | LiveView":
    """The live view on a terminal (unless headless), else progress lines."""
    if not headless and sys.stdout.isatty():
        try:
            from monitor.state import MissionState
            from monitor.view import render
        except ImportError:  # a tree without the live view: lines will do
            return ProgressLines(watch)
        return LiveView(watch, MissionState(mission), render)
    return ProgressLines(watch)

"""A Source the live view (monitor.app) can poll, built from a hand-made picture, and a way to
drive the app headless and read its screen as text."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable

from monitor.app import MonitorApp, screen_text
from monitor.state import MissionState


class FakeSource:
    """The picture as given; `end` makes the next step report the run's end."""

    def __init__(self, state: MissionState, logs: dict[str, list[str]] | None = None) -> None:
        self.state = state
        self.logs = logs or {}
        self.steps = 0
        self.end = ""
        self.left = False

    def step(self, wait: float = 0.0) -> str | None:
        self.steps += 1
        return self.end or None

    def log_tail(self, name: str, lines: int) -> list[str]:
        return self.logs.get(name, [])[-lines:]

    def leave(self) -> None:
        self.left = True


Script = Callable[[MonitorApp, "Pilot"], Awaitable[None]]  # noqa: F821


def drive(app: MonitorApp, script: Script, size: tuple[int, int] = (80, 24)) -> MonitorApp:
    """Run `app` headless at `size` and let `script(app, pilot)` drive it."""

    async def main() -> None:
        async with app.run_test(size=size) as pilot:
            await pilot.pause()
            await script(app, pilot)

    asyncio.run(main())
    return app


async def settle(app: MonitorApp, pilot) -> str:
    """Let the app draw what its state holds now; its screen as text."""
    app.draw()
    await pilot.pause()
    return screen_text(app)

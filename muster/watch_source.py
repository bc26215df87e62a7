"""A run watched from outside (`muster watch`): the Source the live view (monitor.app) polls.

What the view shows is what a passive client hears, seeded, on a local run, from the run's own
event log (the monitor's): a view attached late learns the deaths, kills, revives and
reallocations that happened before it came (`resume_from_log`). While it runs it keeps reading
that log for what no message carries: kills (written by the launcher and `muster kill`) and the
run's end (`run_end`). Without a run directory (`--connect` to another host) the run's end is
when the world and the monitor have both been gone for GONE_FOR seconds.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from monitor.events import parse_events
from monitor.state import MissionState
from protocol.keys import MONITOR_NODE, WORLD_NODE

from .run_logs import tail_lines

TAIL_EVERY = 0.5  # wall s between reads of the run's event log
# wall s a "monitor stopped" end waits for the launcher's summary.json, which says why it
# stopped the run (stalled, a timeout, Ctrl-C): it writes it once every process is down
SUMMARY_WAIT = 10.0
STOPPED = "monitor stopped"  # the monitor's run_end on SIGTERM (monitor.runtime)
GONE_FOR = 3.0  # wall s the world and the monitor stay away before the run counts as ended


def resume_from_log(state: MissionState, events: Path) -> int:
    """Seed `state` from the run's event log; the byte offset read up to (0: no log)."""
    try:
        data = events.read_bytes()
    except OSError:
        return 0
    cut = data.rfind(b"\n") + 1
    if cut:
        state.resume(parse_events(data[:cut]))
    return cut


def run_end_text(rec: dict[str, Any]) -> str:
    """How a `run_end` record reads at the end of a view."""
    if rec.get("achieved"):
        return f"run ended: achieved in {rec['t']:.1f} s"
    return f"run ended: {rec.get('reason') or 'not achieved'} (at {rec['t']:.1f} s)"


class RunSource:
    """Polls a passive bus and the run's event log; says when the run ended."""

    def __init__(self, bus: Any, state: MissionState, run_dir: Path | None, offset: int = 0,
                 clock: Callable[[], float] = time.time) -> None:
        self.bus, self.state, self.run_dir = bus, state, run_dir
        self.clock = clock
        self._offset = offset
        self._next_tail = 0.0
        self._gone_since: float | None = None
        self._seen = False  # the world or the monitor was there once
        self.ended = ""
        self._stopped: tuple[float, str] | None = None  # (seen at, text): awaiting the why

    def step(self, wait: float = 0.0) -> str | None:
        """Take in what arrived (waiting up to `wait` s for it); the run's end, once known."""
        self.bus.poll(timeout=wait)
        now = self.clock()
        if self.run_dir is not None and now >= self._next_tail:
            self._next_tail = now + TAIL_EVERY
            self._read_log(now)
        elif self.run_dir is None:
            self._watch_presence(now)
        self.state.set_rejected(dict(self.bus.stats.rejected))
        self.state.tick(now)
        return self.ended or None

    def _read_log(self, now: float) -> None:
        path = self.run_dir / "events.jsonl"
        try:
            with open(path, "rb") as fh:
                fh.seek(self._offset)
                chunk = fh.read()
        except OSError:
            return
        cut = chunk.rfind(b"\n") + 1
        self._offset += cut
        for rec in parse_events(chunk[:cut]):
            if rec["kind"] == "robot_killed" and rec.get("robot") in self.state.robots:
                self.state.killed(rec["robot"], now)
            elif rec["kind"] == "run_end" and not self.ended and self._stopped is None:
                if rec.get("achieved") or rec.get("reason") != STOPPED:
                    self.ended = run_end_text(rec)
                else:
                    self._stopped = (now, run_end_text(rec))
        if self._stopped is not None and not self.ended:
            why = self._launcher_reason()
            if why:
                self.ended = f"run ended: {why}"
            elif now - self._stopped[0] >= SUMMARY_WAIT:
                self.ended = self._stopped[1]

    def _launcher_reason(self) -> str:
        try:
            summary = json.loads((self.run_dir / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return ""
        return str(summary.get("reason") or "") if isinstance(summary, dict) else ""

    def _watch_presence(self, now: float) -> None:
        present = {WORLD_NODE, MONITOR_NODE} & self.state.nodes
        if present:
            self._seen, self._gone_since = True, None
        elif not self._seen:
            return
        elif self._gone_since is None:
            self._gone_since = now
        elif now - self._gone_since >= GONE_FOR:
            self.ended = "run ended: the world and the monitor left"

    def log_tail(self, name: str, lines: int) -> list[str]:
        if self.run_dir is None:
            return ["(no run directory: the logs are on the run's host)"]
        return tail_lines(self.run_dir / "logs" / f"{name}.log", lines)

    def leave(self) -> None:
        pass


"""A monitor's event log read by a test while the monitor writes it."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

from tests.helpers.procs import Child


class EventTail:
    """The monitor's events.jsonl as it grows (whole lines only)."""

    def __init__(self, path: Path) -> None:
        self.path, self.events, self._pos = path, [], 0

    def read(self) -> list[dict]:
        if self.path.exists():
            with self.path.open() as fh:
                fh.seek(self._pos)
                while (line := fh.readline()).endswith("\n"):
                    self.events.append(json.loads(line))
                    self._pos = fh.tell()
        return self.events

    def wait(self, predicate: Callable[[list[dict]], object], timeout: float, what: str,
             watch: list[Child]) -> object:
        """Poll the log until `predicate(events)` is truthy; fail if a process exits first."""
        deadline = time.monotonic() + timeout
        while not (found := predicate(self.read())):
            gone = [c for c in watch if c.popen.poll() is not None]
            if gone:
                raise AssertionError(f"{gone[0].name} exited while waiting for {what}:\n"
                                     f"{gone[0].output()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no {what} within {timeout} s; last events:\n" +
                                     "\n".join(json.dumps(e) for e in self.events[-15:]))
            time.sleep(0.1)  # polling a file that another process appends to
        return found


def kinds(events: list[dict], kind: str, **match: object) -> list[dict]:
    return [e for e in events if e["kind"] == kind
            and all(e.get(k) == v for k, v in match.items())]

"""The run event log: append-only JSON lines, one record per line (DESIGN.md §7, §9).

Written by the monitor (real runs) and by `muster sim`; read by `muster report` and by the
invariant checker (`monitor.invariants`), which tests and benchmarks share. Each record is a JSON
object with at least `t` (sim seconds) and `kind`; the other fields per kind are:

| kind               | fields                                                             |
|--------------------|--------------------------------------------------------------------|
| run_start          | mission, strategy, robots (list of ids), seed                      |
| robot_alive        | robot                                                              |
| robot_dead         | robot (death observed: liveliness loss or sim kill)                |
| robot_killed       | robot (fault injected: SIGKILL or sim kill; precedes robot_dead)   |
| auction            | task, auction_id, auctioneer                                       |
| award              | task, auction_id, auctioneer, members (list of robot ids)          |
| join / leave       | task, auction_id, robot (+ reason for leave)                       |
| task_started       | task, auction_id, robots (the coalition starts executing)          |
| task_interrupted   | task, auction_id, robots, reason (coalition stopped executing)     |
| task_achieved      | task, robots                                                       |
| reassigned         | task, auction_id, robots, freed_at (a freed task got a coalition)  |
| rejected           | node, reason (a message a receiver dropped)                        |
| run_end            | achieved, makespan, reason                                         |

A coalition "executes" a task from its task_started to the matching task_interrupted or
task_achieved (matched by task and auction_id).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

EVENT_KINDS = ("run_start", "robot_alive", "robot_dead", "robot_killed", "auction", "award",
               "join", "leave", "task_started", "task_interrupted", "task_achieved",
               "reassigned", "rejected", "run_end")

Event = dict[str, Any]


def event(t: float, kind: str, **fields: Any) -> Event:
    """Build one record; `kind` must be one of EVENT_KINDS."""
    if kind not in EVENT_KINDS:
        raise ValueError(f"unknown event kind {kind!r}")
    return {"t": round(float(t), 6), "kind": kind, **fields}


class EventLog:
    """Collects events in memory and, when given a path, appends each one as a JSON line."""

    def __init__(self, path: str | Path | None = None):
        self.events: list[Event] = []
        self._fh: IO[str] | None = open(path, "a", encoding="utf-8") if path else None

    def add(self, t: float, kind: str, **fields: Any) -> Event:
        rec = event(t, kind, **fields)
        self.events.append(rec)
        if self._fh is not None:
            self._fh.write(json.dumps(rec, sort_keys=True) + "\n")
            self._fh.flush()
        return rec

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_events(path: str | Path) -> list[Event]:
    """Read a JSON-lines event log; a torn last line (process killed mid-write) is skipped."""
    return list(_iter_events(Path(path).read_text(encoding="utf-8").splitlines()))


def _iter_events(lines: Iterable[str]) -> Iterator[Event]:
    for line in lines:
        line = line.strip()
        if not line:
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "kind" in rec and "t" in rec:
            yield rec

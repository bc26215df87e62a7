"""The run event log: append-only JSON lines, one record per line (docs/architecture.md §7, §9).

Written by the monitor (real runs) and by `muster sim`; read by `muster report`, by the summary
(`monitor.summary`) and by the invariant checker (`monitor.invariants`), which tests and
benchmarks share. Each record is a JSON object with at least `t` (sim seconds) and `kind`; the
other fields per kind are:

| kind               | fields                                                             |
|--------------------|--------------------------------------------------------------------|
| run_start          | mission, strategy, robots (list of ids), seed                      |
| robot_alive        | robot                                                              |
| robot_dead         | robot (death observed: liveliness loss or sim kill)                |
| robot_killed       | robot (fault injected: SIGKILL or sim kill; precedes robot_dead)   |
| auction            | task, auction_id, auctioneer                                       |
| award              | task, auction_id, auctioneer, members (list of robot ids),         |
|                    | roles ({robot: role index}); coalition (the coalition a recruit    |
|                    | award completes, absent for a new coalition)                       |
| join / leave       | task, auction_id, robot (+ ready, role for join; reason for leave) |
| task_started       | task, auction_id, robots (the coalition starts executing)          |
| task_interrupted   | task, auction_id, robots, reason (coalition stopped executing)     |
| task_achieved      | task, robots                                                       |
| reassigned         | task, auction_id, robots, freed_at (a freed task got a coalition)  |
| rejected           | node, reason, count (messages a receiver dropped since the last)   |
| messages           | counts ({type: n}), by_task ({task: {type: n}}), rejected          |
|                    | ({reason: n}); cumulative since the run started                    |
| pose               | robot, x, y, battery (low rate: a robot moved >= POSE_MIN_DIST m)  |
| monitor_restart    | resumed (records read): a monitor took over an existing log; the   |
|                    | records it reconstructs from snapshots follow, `recovered: true`   |
| run_end            | achieved, makespan, reason (+ strategy when run_start had none);   |
|                    | the monitor writes one when every task is achieved, or on SIGTERM  |

Optional fields on any record:
- `wall`: wall-clock time (unix seconds) the monitor wrote it; real runs only (`muster sim`
  logs stay deterministic). The launcher and `muster report` use it for detection and
  reassignment latencies.
- `recovered: true`: the record was reconstructed by a restarted monitor from `get snapshot/*`
  (it happened while no monitor was listening); its `t` is the best known time.

A coalition "executes" a task from its task_started to the matching task_interrupted or
task_achieved (matched by task and auction_id). `messages` records are written periodically
and at the end of a run; the last one holds the run's totals.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO, Any

EVENT_KINDS = ("run_start", "robot_alive", "robot_dead", "robot_killed", "auction", "award",
               "join", "leave", "task_started", "task_interrupted", "task_stalled",
               "task_achieved",
               "reassigned", "rejected", "messages", "pose", "object", "monitor_restart",
               "run_end")

Event = dict[str, Any]


def event(t: float, kind: str, **fields: Any) -> Event:
    """Build one record; `kind` must be one of EVENT_KINDS."""
    if kind not in EVENT_KINDS:
        raise ValueError(f"unknown event kind {kind!r}")
    return {"t": round(float(t), 6), "kind": kind, **fields}


class EventLog:
    """Collects events in memory and, when given a path, appends each one as a JSON line.

    Args:
        path: the log file (opened for append), or None for memory only.
        clock: when given, every record gets `wall` = clock() (the monitor passes time.time).
        keep: False to not keep records in memory (a long-running monitor).
    """

    def __init__(self, path: str | Path | None = None, *,
                 clock: Callable[[], float] | None = None, keep: bool = True):
        self.events: list[Event] = []
        self.clock, self.keep = clock, keep
        self.listeners: list[Callable[[Event], None]] = []
        self._fh: IO[str] | None = open(path, "a", encoding="utf-8") if path else None

    def add(self, t: float, kind: str, **fields: Any) -> Event:
        rec = event(t, kind, **fields)
        if self.clock is not None:
            rec["wall"] = round(self.clock(), 6)
        if self.keep:
            self.events.append(rec)
        if self._fh is not None:
            self._fh.write(json.dumps(rec, sort_keys=True) + "\n")
            self._fh.flush()
        for listener in self.listeners:
            listener(rec)
        return rec

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def append_event(path: str | Path, rec: Event) -> None:
    """Append one record to a log another process is writing (e.g. the launcher's
    robot_killed): one O_APPEND write of one line, which Linux keeps whole for local files."""
    if rec.get("kind") not in EVENT_KINDS or "t" not in rec:
        raise ValueError(f"not an event record: {rec!r}")
    line = (json.dumps(rec, sort_keys=True) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def read_events(path: str | Path) -> list[Event]:
    """Read a JSON-lines event log; a torn last line (process killed mid-write) is skipped."""
    return list(_iter_events(Path(path).read_text(encoding="utf-8").splitlines()))


def parse_events(data: bytes) -> list[Event]:
    """The records of a chunk of an event log (a reader following the log as it grows)."""
    return list(_iter_events(data.decode("utf-8", "replace").splitlines()))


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

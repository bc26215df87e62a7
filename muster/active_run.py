"""Is a `muster up` run going? Read from its run directory alone, without the network.

A run is over when its monitor logged `run_end` (and no `monitor_restart` followed: a restarted
monitor goes on with the run), or when its launcher is gone (or its pid now belongs to another
process). `muster watch`/`status` ask this first: connecting to the router of a finished run
only ends, after the connect timeout, in a Zenoh error.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from .errors import UsageError
from .procfs import recorded_stat
from .rundir import RUNS_ROOT, RunDir, RunTable, latest_run

TAIL_BYTES = 256 * 1024  # the end of events.jsonl: run_end is among its last records


@dataclass(frozen=True)
class RunEnd:
    """How a run is known to be over: `wall` (unix s, None if unknown) and why."""

    wall: float | None
    why: str  # "ended" (run_end logged) or "launcher gone"


def tail_records(path: Path, size: int = TAIL_BYTES) -> list[dict]:
    """The records in the last `size` bytes of a JSON-lines file (a cut first line dropped)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            start = max(0, fh.tell() - size)
            fh.seek(start)
            chunk = fh.read()
    except OSError:
        return []
    lines = chunk.splitlines()
    if start > 0:
        lines = lines[1:]
    out = []
    for line in lines:
        try:
            rec = json.loads(line)
        except ValueError:
            continue  # a torn last line while the monitor writes
        if isinstance(rec, dict):
            out.append(rec)
    return out


def logged_end(records: list[dict]) -> RunEnd | None:
    """The last run_end of `records` that no monitor_restart follows, or None."""
    for rec in reversed(records):
        if rec.get("kind") == "monitor_restart":
            return None
        if rec.get("kind") == "run_end":
            wall = rec.get("wall")
            return RunEnd(float(wall) if isinstance(wall, (int, float)) else None, "ended")
    return None


def launcher_running(table: RunTable) -> bool:
    """Whether the process that wrote pids.json still runs (not a later one with its pid)."""
    stat = recorded_stat(table.launcher_pid, table.started)
    return stat is not None and stat.state not in ("Z", "X", "x")


def run_end(rd: RunDir, table: RunTable) -> RunEnd | None:
    """None while the run goes on; else how and when it ended."""
    records = tail_records(rd.events)
    end = logged_end(records)
    if end is not None:
        return end
    if launcher_running(table):
        return None
    walls = [r["wall"] for r in records if isinstance(r.get("wall"), (int, float))]
    return RunEnd(max(walls) if walls else _mtime(rd.pids), "launcher gone")


def describe(end: RunEnd, table: RunTable) -> str:
    at = "at an unknown time" if end.wall is None else f"at {clock(end.wall)}"
    if end.why == "ended":
        return f"ended {at}"
    return f"its launcher (pid {table.launcher_pid}) is gone; last heard {at}"


def active_run(run_dir: str | Path | None = None, root: Path = RUNS_ROOT) -> tuple[RunDir,
                                                                                  RunTable]:
    """The run directory (the latest under `root` unless given) and its table, if the run
    goes on; UsageError "no active run in ..." saying what the latest one did otherwise."""
    if run_dir is not None:
        rd = RunDir(Path(run_dir))
        table = rd.read_table()
        end = run_end(rd, table)
        if end is not None:
            raise UsageError(f"no active run in {rd.path}: {describe(end, table)}")
        return rd, table
    try:
        rd = latest_run(root)
    except UsageError:
        raise UsageError(f"no active run in {root}/ (no run there yet; start one with "
                         "`muster up MISSION`)") from None
    table = rd.read_table()
    end = run_end(rd, table)
    if end is not None:
        raise UsageError(f"no active run in {root}/ (latest: {rd.path}, "
                         f"{describe(end, table)})")
    return rd, table


def clock(wall: float) -> str:
    """Local date and time of a unix time, to the second."""
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(wall))


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime
    except OSError:
        return None

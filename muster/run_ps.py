"""`muster ps`: one row per process of a run, from its pids.json and /proc.

State is the kernel's (running, sleeping, stopped (SIGSTOP), zombie) while the recorded process
still holds its pid (muster.procfs: pids are reused); a process that is gone is `killed` when
the run logged a kill of it since it started (`--kill`, `muster kill`: `robot_killed` in
events.jsonl), else `exited`. CPU % is the process's CPU time over its life so far, as ps(1)
shows it; memory is PSS (muster.resources), which counts a page shared by N processes 1/N in
each, so that the rows add up to what the run takes.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass

from .active_run import describe, launcher_running, run_end
from .procfs import START_SLACK, recorded_stat
from .resources import pss_kb
from .rundir import ProcInfo, RunDir, RunTable

ROLE_ORDER = ("router", "world", "monitor", "agent")


@dataclass(frozen=True)
class PsRow:
    name: str
    role: str
    pid: int
    state: str
    cpu_seconds: float | None  # None once the process is gone
    cpu_percent: float | None
    pss_mb: float | None
    started: float  # unix s, as recorded
    revived: int


def kills_logged(rd: RunDir) -> dict[str, float]:
    """Robot -> wall time of the last kill the run logged of it (robot_killed records)."""
    out: dict[str, float] = {}
    try:
        with open(rd.events, "rb") as fh:
            for line in fh:
                if b'"robot_killed"' not in line:  # (no JSON parse for the rest of the log)
                    continue
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue
                if rec.get("kind") == "robot_killed" and isinstance(rec.get("wall"),
                                                                     (int, float)):
                    out[str(rec.get("robot"))] = max(out.get(str(rec.get("robot")), 0.0),
                                                     float(rec["wall"]))
    except OSError:
        pass
    return out


def ps_row(info: ProcInfo, kills: dict[str, float], now: float) -> PsRow:
    """The row of one recorded process, read from /proc now."""
    stat = recorded_stat(info.pid, info.started, info.argv)
    base = dict(name=info.name, role=info.role, pid=info.pid, started=info.started,
                revived=info.revived)
    if stat is None or stat.state in ("X", "x"):
        kill = kills.get(info.name)  # (a kill of an earlier process of that name: not this)
        killed = kill is not None and kill >= info.started - START_SLACK
        return PsRow(state="killed" if killed else "exited", cpu_seconds=None,
                     cpu_percent=None, pss_mb=None, **base)
    life = max(now - stat.start_wall, 1e-3)
    pss = pss_kb(info.pid)
    return PsRow(state=stat.state_name, cpu_seconds=round(stat.cpu_seconds, 2),
                 cpu_percent=round(100.0 * stat.cpu_seconds / life, 1),
                 pss_mb=None if pss is None else round(pss / 1024.0, 1), **base)


def ps_rows(rd: RunDir, table: RunTable, now: float | None = None) -> list[PsRow]:
    """Every process of the run: router, world, monitor, then the agents in id order."""
    now = time.time() if now is None else now
    kills = kills_logged(rd)
    rows = [ps_row(p, kills, now) for p in table.processes.values()]
    rank = {r: i for i, r in enumerate(ROLE_ORDER)}
    return sorted(rows, key=lambda r: (rank.get(r.role, len(rank)), _natural(r.name)))


def ps_report(rd: RunDir, table: RunTable) -> dict:
    """What `muster ps --json` prints: the run, its launcher, every process."""
    end = run_end(rd, table)
    return {"run_dir": str(rd.path), "mission": table.mission, "router": table.router,
            "launcher": {"pid": table.launcher_pid, "running": launcher_running(table)},
            "state": "running" if end is None else describe(end, table),
            "processes": [asdict(r) for r in ps_rows(rd, table)]}


def _natural(name: str) -> tuple:
    head = name.rstrip("0123456789")
    tail = name[len(head):]
    return (head, int(tail) if tail else -1)

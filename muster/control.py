"""`muster kill` and `muster revive` as plain functions: one process of a running `muster up`.

Both read the run's pids.json (the latest run under runs/ unless a run directory is given).
`kill` SIGKILLs the process group of one robot (or the monitor), a crash as far as the others
can tell. `revive` starts it again with the same command line, its output appended to its log,
records the new pid in pids.json (the launcher re-reads it when it stops the run, so the revived
process is stopped too) and waits until its liveliness token is seen.
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass
from pathlib import Path

from .children import alive, signal_group, spawn_detached
from .errors import UsageError
from .rundir import ProcInfo, RunDir, RunTable, latest_run, revived

CONTROLLABLE = ("agent", "monitor")  # the router and the world are the run itself


@dataclass(frozen=True)
class Target:
    run: RunDir
    table: RunTable
    info: ProcInfo


def find_target(name: str, run_dir: str | Path | None) -> Target:
    """The process `name` of an active run; UsageError when there is no such run or process."""
    rd = RunDir(Path(run_dir)) if run_dir is not None else latest_run()
    table = rd.read_table()
    if not alive(table.launcher_pid):
        raise UsageError(f"no active run in {rd.path}: its launcher (pid {table.launcher_pid}) "
                         "has exited")
    info = table.processes.get(name)
    if info is None or info.role not in CONTROLLABLE:
        names = sorted(p.name for p in table.processes.values() if p.role in CONTROLLABLE)
        raise UsageError(f"no robot {name!r} in the run {rd.path} (known: {', '.join(names)})")
    return Target(rd, table, info)


def kill(name: str, run_dir: str | Path | None = None) -> ProcInfo:
    """SIGKILL the process group of `name`; returns what was killed."""
    t = find_target(name, run_dir)
    if not alive(t.info.pid):
        raise UsageError(f"{name} is not running (pid {t.info.pid} has exited); "
                         f"`muster revive {name}` starts it again")
    signal_group(t.info.pgid, signal.SIGKILL)
    return t.info


def revive(name: str, run_dir: str | Path | None = None, timeout: float = 30.0) -> ProcInfo:
    """Start `name` again with its recorded command line; returns its new entry once its
    liveliness token is seen (UsageError if it is still running or does not come up)."""
    t = find_target(name, run_dir)
    if alive(t.info.pid):
        raise UsageError(f"{name} is still running (pid {t.info.pid}); `muster kill {name}` "
                         "first")
    pid = spawn_detached(t.info)
    info = revived(t.info, pid, time.time())
    t.run.update_process(info)
    _wait_token(name, pid, t.table, timeout, Path(info.log))
    return info


def _wait_token(name: str, pid: int, table: RunTable, timeout: float, log: Path) -> None:
    """Wait (bounded) for `name`'s liveliness token, watching that the process stays alive."""
    from protocol.bus import BusError
    from protocol.zenoh_bus import ZenohBus

    seen: set[str] = set()
    try:
        bus = ZenohBus(f"revive-{name}", table.mission, table.router, connect_timeout_ms=3000)
    except BusError as exc:
        raise UsageError(f"started {name} (pid {pid}) but cannot watch for it: {exc}") from None
    with bus:
        bus.watch_liveliness(lambda node, up: seen.add(node) if up else seen.discard(node))
        deadline = time.monotonic() + timeout
        while name not in seen or not alive(pid):
            if not alive(pid):
                raise UsageError(f"{name} (pid {pid}) exited before it came up; see {log}")
            if time.monotonic() > deadline:
                raise UsageError(f"{name} (pid {pid}) did not come up within {timeout:g} s; "
                                 f"see {log}")
            bus.poll(timeout=0.1)

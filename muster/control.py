"""`muster kill` and `muster revive` as plain functions: one process of a running `muster up`.

Both read the run's pids.json (the latest run under runs/ unless a run directory is given).
`kill` SIGKILLs the process group of one robot (or the monitor), a crash as far as the others
can tell, and stops the robot's body in the world (muster.crash). `revive` starts it again with
the same command line, its output appended to its log, records the new pid in pids.json (the
launcher re-reads it when it stops the run, so the revived process is stopped too), lets its
body move again and waits until its liveliness token is seen.
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from monitor.events import append_event, event
from protocol.messages import Fault, WorldState

from .children import alive, signal_group, spawn_detached
from .crash import crash_faults, revive_faults
from .errors import UsageError
from .rundir import ProcInfo, RunDir, RunTable, latest_run, revived
from .secure_run import operator_access
from .zenoh_access import base_config

if TYPE_CHECKING:
    from protocol.zenoh_bus import ZenohBus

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
    wall = time.time()
    signal_group(t.info.pgid, signal.SIGKILL)
    if t.info.role == "agent":
        with _bus(f"kill-{name}", t) as bus:
            ws = _world_state(bus)
            _publish_faults(bus, crash_faults(name, ws))
        # Into the monitor's log, as the launcher does for --kill.
        append_event(t.run.events, event(ws.time if ws else 0.0, "robot_killed", robot=name,
                                         wall=round(wall, 6)))
    return t.info


def revive(name: str, run_dir: str | Path | None = None, timeout: float = 30.0) -> ProcInfo:
    """Start `name` again with its recorded command line; returns its new entry once its
    liveliness token is seen (UsageError if it is still running or does not come up)."""
    t = find_target(name, run_dir)
    if alive(t.info.pid):
        raise UsageError(f"{name} is still running (pid {t.info.pid}); `muster kill {name}` "
                         "first")
    with _bus(f"revive-{name}", t) as bus:
        seen: set[str] = set()
        bus.watch_liveliness(lambda node, up: seen.add(node) if up else seen.discard(node))
        pid = spawn_detached(t.info)
        info = revived(t.info, pid, time.time())
        t.run.update_process(info)
        if t.info.role == "agent":
            _publish_faults(bus, revive_faults(name))
        _wait_token(bus, seen, name, pid, timeout, Path(info.log))
    return info


def _bus(node: str, t: Target) -> "ZenohBus":
    """A client of the run's router, as the operator when the run is secured (`muster up
    --secure`: the router admits nobody without credentials)."""
    from protocol.bus import BusError
    from protocol.zenoh_bus import ZenohBus

    try:
        return ZenohBus(node, t.table.mission, t.table.router, connect_timeout_ms=3000,
                        base=base_config(operator_access(t.run.path)))
    except BusError as exc:
        raise UsageError(f"cannot reach the run's router: {exc}") from None


def _world_state(bus: "ZenohBus", timeout: float = 1.0) -> WorldState | None:
    """The next world/state (None if the world is silent for `timeout` s)."""
    got: list[WorldState] = []
    bus.subscribe(bus.keys.world_state(), lambda k, e: got.append(e.body), latest_only=True)
    deadline = time.monotonic() + timeout
    while not got and time.monotonic() < deadline:
        bus.poll(timeout=0.05)
    return got[-1] if got else None


def _publish_faults(bus: "ZenohBus", faults: list[Fault]) -> None:
    # A fresh session must learn the world's subscription before its first put reaches it.
    if faults and bus.wait_subscribers(bus.keys.fault(bus.node), "fault", timeout=2.0):
        for fault in faults:
            bus.publish(fault)


def _wait_token(bus: "ZenohBus", seen: set[str], name: str, pid: int, timeout: float,
                log: Path) -> None:
    """Wait (bounded) for `name`'s liveliness token, watching that the process stays alive."""
    deadline = time.monotonic() + timeout
    while name not in seen:
        if not alive(pid):
            raise UsageError(f"{name} (pid {pid}) exited before it came up; see {log}")
        if time.monotonic() > deadline:
            raise UsageError(f"{name} (pid {pid}) did not come up within {timeout:g} s; "
                             f"see {log}")
        bus.poll(timeout=0.1)

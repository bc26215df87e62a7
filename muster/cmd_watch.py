"""`muster watch` (live view of a running mission) and `muster status` (one snapshot).

Both attach from any terminal as a passive Zenoh client (no liveliness token: nobody sees
them), feed their own reducer (monitor.state) and seed it from `get snapshot/*` first.

Where to connect: --connect and --mission, or else the latest run directory under runs/ (or
--run-dir): its pids.json, written by `muster up`, names the router endpoint (`router`) and the
mission id (`mission`). The mission definition comes from the `mission` queryable (the monitor
serves it), else from the run directory's mission.toml. A secured run's router (`muster up
--secure`) admits only known users: the view connects as the operator, with the password the
run directory holds (muster.secure_run).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors
from .zenoh_access import ZenohAccess


@dataclass(frozen=True)
class Target:
    endpoint: str
    mission: str
    run_dir: Path | None
    access: ZenohAccess = ZenohAccess()  # the operator's credentials for a secured run


def resolve_target(connect: str | None, mission: str | None,
                   run_dir: str | None = None, root: Path | None = None) -> Target:
    """--connect/--mission, completed from a run directory's pids.json (the latest under runs/
    unless --run-dir names one). UsageError when neither says enough, and when the endpoint
    would come from a run that is over ("no active run in ...", read from its directory).
    The run directory named by --run-dir, or the one whose router is reached, lends its
    operator credentials when the run is secured."""
    from .active_run import active_run
    from .rundir import RUNS_ROOT, RunDir, latest_run
    from .secure_run import operator_access

    if connect and mission:
        path = Path(run_dir) if run_dir else None
        return Target(connect, mission, path, operator_access(path) if path else ZenohAccess())
    if connect is None:  # the run's own router: only while the run goes on
        rd, table = active_run(run_dir, root or RUNS_ROOT)
    else:
        rd = RunDir(Path(run_dir)) if run_dir else latest_run(root or RUNS_ROOT)
        table = rd.read_table()
    # The latest run's password is not offered to a router that is not that run's.
    ours = connect is None or run_dir is not None or connect == table.router
    return Target(connect or table.router, mission or table.mission, rd.path,
                  operator_access(rd.path) if ours else ZenohAccess())


# ms a watcher waits for a router that does not answer (Zenoh's default here is 5 s); one that
# refuses the connection is reported at once (muster.endpoint_probe).
WATCH_CONNECT_MS = 1500


def open_bus(target: Target):
    """A passive client of the target's router; UsageError, within WATCH_CONNECT_MS, if none."""
    from protocol.bus import BusError
    from protocol.zenoh_bus import ZenohBus

    from .endpoint_probe import refused
    from .zenoh_access import base_config

    if refused(target.endpoint):
        raise UsageError(f"nobody listens at {target.endpoint} (connection refused): is the "
                         "run up, and is that its router's endpoint?")
    try:
        return ZenohBus(f"watch-{os.getpid()}", target.mission, target.endpoint,
                        connect_timeout_ms=WATCH_CONNECT_MS, base=base_config(target.access))
    except (BusError, ValueError) as exc:
        raise UsageError(str(exc)) from None


def load_target_mission(bus, target: Target, timeout: float = 1.0):
    """The Mission of a running run: from `get mission`, else the run directory's file."""
    from missions.loader import load_mission, loads_mission
    from monitor.attach import fetch_mission

    doc = fetch_mission(bus, timeout)
    if doc is not None:
        return loads_mission(doc.toml, source=f"mission served on {target.endpoint}")
    if target.run_dir is not None and (target.run_dir / "mission.toml").exists():
        return load_mission(target.run_dir / "mission.toml")
    raise UsageError(f"mission {target.mission!r}: nobody serves its definition at "
                     f"{target.endpoint} (is the run up? is the mission id right?) and no "
                     "run directory with mission.toml was given")


def open_state(target: Target, listen: float = 0.0):
    """A passive bus and a reducer seeded from the run's event log (when the run directory is
    here), attached to the bus and brought up to date from snapshots; (bus, state, the log's
    offset read up to)."""
    bus = open_bus(target)  # (first: a router that is not there is told before any import)
    try:
        from monitor.attach import attach, fetch_snapshots
        from monitor.state import MissionState

        from .watch_source import resume_from_log

        state = MissionState(load_target_mission(bus, target))
        offset = resume_from_log(state, target.run_dir / "events.jsonl") \
            if target.run_dir is not None else 0
        attach(bus, state, time.time)
        state.rebuild(fetch_snapshots(bus), time.time())
        deadline = time.time() + listen
        while time.time() < deadline:
            bus.poll(timeout=min(0.1, max(0.0, deadline - time.time())))
        state.set_rejected(dict(bus.stats.rejected))
        state.tick(time.time())
    except BaseException:
        bus.close()
        raise
    return bus, state, offset


def watch(
    connect: Optional[str] = typer.Option(None, "--connect", "-e",
                                          help="Router endpoint (default: the latest run's)."),
    mission: Optional[str] = typer.Option(None, "--mission", "-m",
                                          help="Mission id (default: the latest run's)."),
    run_dir: Optional[str] = typer.Option(None, "--run-dir", help="Run directory to attach "
                                                                  "to (default: latest)."),
    refresh: float = typer.Option(4.0, "--refresh", help="Screen refreshes per second."),
    duration: Optional[float] = typer.Option(None, "--duration",
                                             help="Stop after S seconds (default: Ctrl-C)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """Live view of a running mission: tasks by state (stalled ones marked), robots (why idle),
    coalitions, events, message rates, the arena map (m). Keys: ? lists them (1-5 tables, s/r
    sort, / filter, Enter details and log tail, p pause, q leave). Ends when the run ends,
    saying how; q or Ctrl-C leaves, the run is not affected.

    Example: muster watch --connect tcp/127.0.0.1:7447 --mission warehouse
    """
    with user_errors(verbose):
        if not refresh > 0:
            raise UsageError(f"--refresh {refresh}: expected a positive rate")
        run_watch(resolve_target(connect, mission, run_dir), refresh, duration)


def run_watch(target: Target, refresh: float, duration: float | None) -> None:
    """The interactive view on a terminal, else a line per second; both end with the run."""
    from rich.console import Console

    from monitor.view import render

    from .watch_source import RunSource

    bus, state, offset = open_state(target)
    source = RunSource(bus, state, target.run_dir, offset)
    try:
        if sys.stdout.isatty():
            from monitor.app import MonitorApp

            app = MonitorApp(source, refresh=refresh, duration=duration)
            app.run()
            ended, clocks = app.return_value or "", app.clocks
            console = Console()
            console.print(render(state, clocks, console.width))
        else:
            ended = watch_lines(source, refresh, duration, print)
            Console().print(render(state))  # (the last picture, for the log it goes to)
    finally:
        bus.close()
    if ended:
        print(ended, flush=True)


def watch_lines(source, refresh: float, duration: float | None, out) -> str:
    """Without a terminal: one line per second until the run ends (its end), Ctrl-C or
    `duration` wall seconds ("")."""
    from monitor.clocks import Clocks
    from monitor.rows import Frame

    stop: list[bool] = []
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.append(True))
    clocks = Clocks(source.state.mission)
    end = time.monotonic() + duration if duration is not None else float("inf")
    next_line = 0.0
    ended = None
    while not stop and time.monotonic() < end and not ended:
        ended = source.step(wait=min(0.05, 1.0 / refresh))
        now = time.monotonic()
        if now >= next_line or ended:
            next_line = now + 1.0
            f = Frame.of(source.state, clocks)
            done = sum(1 for s in f.states.values() if s == "achieved")
            alive = sum(1 for r in source.state.robots.values() if r.alive)
            out(f"[watch] t={source.state.sim_time:7.1f} s  tasks {done}/{len(f.states)}  "
                f"robots {alive}/{len(source.state.robots)}"
                + (f"  stalled {', '.join(sorted(f.stalled))}" if f.stalled else ""))
    return ended or ""


def status(
    connect: Optional[str] = typer.Option(None, "--connect", "-e",
                                          help="Router endpoint (default: the latest run's)."),
    mission: Optional[str] = typer.Option(None, "--mission", "-m",
                                          help="Mission id (default: the latest run's)."),
    run_dir: Optional[str] = typer.Option(None, "--run-dir", help="Run directory (default: "
                                                                  "latest)."),
    as_json: bool = typer.Option(False, "--json", help="Print the picture as JSON."),
    listen: float = typer.Option(1.0, "--listen", help="Seconds to listen after the "
                                                       "snapshots (rates, fresh statuses)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """One snapshot of a running mission (tables, or JSON with --json).

    Example: muster status --json
    """
    with user_errors(verbose):
        if listen < 0:
            raise UsageError(f"--listen {listen}: expected seconds >= 0")
        bus, state, _ = open_state(resolve_target(connect, mission, run_dir), listen)
        bus.close()
    if as_json:
        print(json.dumps(state.to_json(), indent=2))
        return
    from rich.console import Console

    from monitor.view import render

    Console().print(render(state))


def register(app: typer.Typer) -> None:
    app.command("watch")(watch)
    app.command("status")(status)

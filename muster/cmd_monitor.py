"""`muster monitor`: the monitor process (event log, snapshot/monitor) for one mission."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors
from .zenoh_access import (ZenohAccess, access, base_config, config_option, password_file_option,
                           tls_ca_option, tls_cert_option, tls_key_option, user_option)


def monitor(
    mission_file: str = typer.Option(..., "--mission", "-m",
                                     help="Mission file (.toml or PSPLIB .sm)."),
    connect: Optional[list[str]] = typer.Option(
        None, "--connect", "-e", help="Router endpoint, e.g. tcp/127.0.0.1:7447 (repeatable; "
                                      "or the connect endpoints of --config)."),
    run_dir: Path = typer.Option(..., "--run-dir", help="Run directory: events.jsonl is "
                                                        "appended there (a restart resumes it)."),
    robots: Optional[int] = typer.Option(None, "--robots", "-n",
                                         help="Resize the fleet to N robots (as muster up)."),
    strategy: str = typer.Option("", "--strategy", help="Strategy name for run_start."),
    seed: int = typer.Option(0, "--seed", help="Seed for run_start."),
    config: Optional[Path] = config_option(),
    user: Optional[str] = user_option(),
    password_file: Optional[Path] = password_file_option(),
    tls_ca: Optional[Path] = tls_ca_option(),
    tls_cert: Optional[Path] = tls_cert_option(),
    tls_key: Optional[Path] = tls_key_option(),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Info logs; tracebacks."),
) -> None:
    """Listen to a whole mission and write its event log; serves snapshot/monitor and mission.

    Prints `MONITOR_READY <mission> <events file>` once subscribed and its liveliness token is
    declared; exits 0 on SIGTERM or Ctrl-C. Example:

        muster monitor --mission missions/smoke.toml --connect tcp/127.0.0.1:7447 --run-dir runs/x
    """
    with user_errors(verbose):
        run_monitor(mission_file, connect, run_dir, robots=robots, strategy=strategy, seed=seed,
                    verbose=verbose,
                    access=access(config, user, password_file, tls_ca, tls_cert, tls_key))


def run_monitor(mission_file: str, connect: list[str], run_dir: Path, *,
                robots: int | None = None, strategy: str = "", seed: int = 0,
                verbose: bool = False,
                access: ZenohAccess = ZenohAccess()) -> None:
    """Load, connect, run until SIGTERM/SIGINT. Raises UsageError / MissionError."""
    import logging

    from monitor.runtime import MONITOR_NODE, MonitorRuntime
    from protocol.bus import BusError
    from protocol.zenoh_bus import ZenohBus

    from .inputs import check_file, load_any

    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, stream=sys.stderr,
                        format="monitor: %(message)s")
    check_file(mission_file, "--mission")
    mission = load_any(mission_file, robots)
    if run_dir.exists() and not run_dir.is_dir():
        raise UsageError(f"--run-dir {run_dir}: not a directory")
    try:
        bus = ZenohBus(MONITOR_NODE, mission.id, connect or [], base=base_config(access))
    except BusError as exc:
        raise UsageError(str(exc)) from None
    rt = MonitorRuntime(mission, bus, run_dir, strategy=strategy, seed=seed)
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: rt.stop())
    try:
        rt.setup()
        print("MONITOR_READY", mission.id, rt.path, flush=True)
        rt.run()
    finally:
        rt.finish()
        bus.close()
    print(f"MONITOR_DONE achieved={rt.state.achieved}/{len(mission.tasks)}", flush=True)


def register(app: typer.Typer) -> None:
    app.command("monitor")(monitor)

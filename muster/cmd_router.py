"""`muster router`: run a Zenoh router for muster processes (a Python session in router mode)."""

from __future__ import annotations

import signal
import threading
from typing import Optional

import typer

from .errors import UsageError, user_errors


def router(
    listen: Optional[list[str]] = typer.Option(
        None, "--listen", "-l", help="Endpoint to listen on (repeatable). Default tcp/127.0.0.1:7447."),
    connect: Optional[list[str]] = typer.Option(
        None, "--connect", "-e", help="Another router to connect to (repeatable)."),
    config: Optional[str] = typer.Option(
        None, "--config", "-c", help="Zenoh JSON5 config file; --listen/--connect override it."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Zenoh info logs; tracebacks."),
) -> None:
    """Run a Zenoh router; prints `ROUTER_READY <endpoint> <zid>` once listening.

    Stops cleanly (exit 0) on SIGTERM or Ctrl-C. Example:

        muster router --listen tcp/127.0.0.1:7447
    """
    # Imported here so `muster --help` and other commands do not pay for zenoh.
    from protocol.router import RouterError, run_router

    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    with user_errors(verbose):
        try:
            run_router(listen or [], connect or [], config_file=config, verbose=verbose, stop=stop)
        except RouterError as exc:
            raise UsageError(str(exc)) from None


def register(app: typer.Typer) -> None:
    app.command("router")(router)

"""`muster router`: run a Zenoh router for muster processes (a Python session in router mode)."""

from __future__ import annotations

import os
import signal
import threading
from typing import Optional

import typer

from .errors import UsageError, user_errors

CLOSE_GRACE = 5.0  # wall s a stopping router gives its session's close
ALARM_AFTER = 8  # wall s (whole): then the kernel ends the process, GIL or not


def arm_exit(grace: float = CLOSE_GRACE, alarm_after: int = ALARM_AFTER) -> None:
    """Make sure a stopping process ends even when its session's close hangs.

    After `grace` a thread calls os._exit(0). That thread needs the GIL, and a close that hangs
    inside zenoh while holding it starves the thread (seen once in CI: a router outlived the 20 s
    of its test after its launcher was SIGKILLed). So SIGALRM, left at its default action, also
    ends the process after `alarm_after`: the kernel acts on it without running Python."""
    killer = threading.Timer(grace, os._exit, (0,))
    killer.daemon = True
    killer.start()
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.alarm(alarm_after)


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

    def on_signal(*_: object) -> None:
        stop.set()
        # Closing the session can stall when every peer goes at once (a launcher SIGKILLed:
        # its children all stop together); a router has nothing to save, so it does not wait
        # long for that.
        arm_exit()

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, on_signal)
    with user_errors(verbose):
        try:
            run_router(listen or [], connect or [], config_file=config, verbose=verbose, stop=stop)
        except RouterError as exc:
            raise UsageError(str(exc)) from None


def register(app: typer.Typer) -> None:
    app.command("router")(router)

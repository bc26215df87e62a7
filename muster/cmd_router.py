"""`muster router`: run a Zenoh router for muster processes (a Python session in router mode)."""

from __future__ import annotations

import os
import signal
import threading
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors
from .zenoh_access import (access, base_config, password_file_option, tls_ca_option,
                           tls_cert_option, tls_key_option, user_option)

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
    config: Optional[Path] = typer.Option(
        None, "--config", "-c", help="Zenoh JSON5 config file (e.g. from `muster deploy acl`); "
                                     "--listen/--connect override its endpoints."),
    user: Optional[str] = user_option(),
    password_file: Optional[Path] = password_file_option(),
    tls_ca: Optional[Path] = typer.Option(
        None, "--tls-ca", help="PEM CA certificate: with --tls-cert, clients and other "
                               "routers must present a certificate it signed (mutual TLS)."),
    tls_cert: Optional[Path] = typer.Option(
        None, "--tls-cert", help="PEM certificate this router presents on its tls/ "
                                 "endpoints and its links to other routers (with --tls-key)."),
    tls_key: Optional[Path] = tls_key_option(),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Zenoh info logs; tracebacks."),
) -> None:
    """Run a Zenoh router; prints `ROUTER_READY <endpoint> <zid>` once listening.

    --user/--password-file are the credentials it presents to the routers it connects to;
    the users it accepts and its ACL come from --config (`muster deploy acl`). Stops cleanly
    (exit 0) on SIGTERM or Ctrl-C. Examples:

        muster router --listen tcp/127.0.0.1:7447
        muster router --config acl.json5 --listen tls/0.0.0.0:7447 \\
            --tls-ca ca.pem --tls-cert router.pem --tls-key router.key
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
        acc = access(config, user, password_file, tls_ca, tls_cert, tls_key)
        base = base_config(acc, router=True)
        try:
            run_router(listen or [], connect or [], config_file=str(config) if config else None,
                       base=base, verbose=verbose, stop=stop)
        except RouterError as exc:
            raise UsageError(str(exc)) from None


def register(app: typer.Typer) -> None:
    app.command("router")(router)

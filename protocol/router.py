"""A Zenoh router in a Python process (`muster router`; docs/zenoh.md §12).

Every muster process is a client of a router. This one is a plain zenoh session in router mode:
loopback by default, multicast off, and one readiness line on stdout once it listens:

    ROUTER_READY tcp/127.0.0.1:7447 <zid>

Across machines the same config (listen/connect endpoints, TLS, ACL) runs in the real `zenohd`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import zenoh

from .zenoh_config import EndpointError, init_logging, router_config

READY_PREFIX = "ROUTER_READY"


class RouterError(Exception):
    """The router cannot start: bad endpoint, port in use, unreadable config. Exit code 2."""


def open_router(listen: Sequence[str] = (), connect: Sequence[str] = (), *,
                config_file: str | None = None,
                base: zenoh.Config | None = None) -> tuple[zenoh.Session, str]:
    """Open a router session; returns it with the endpoint to announce (the first listen one).

    Raises RouterError with a sentence for people."""
    try:
        config = router_config(listen, connect, config_file=config_file, base=base)
    except EndpointError as exc:
        raise RouterError(str(exc)) from None
    except zenoh.ZError as exc:
        raise RouterError(f"config file {config_file}: {_short(exc)}") from None
    except OSError as exc:
        raise RouterError(f"config file {config_file}: {exc.strerror or exc}") from None
    endpoints = _listen_endpoints(config)
    try:
        session = zenoh.open(config)
    except zenoh.ZError as exc:
        text = str(exc)
        if "Address already in use" in text:
            raise RouterError(f"cannot listen on {', '.join(endpoints)}: address already in "
                              "use (another router running? choose another --listen port)") from None
        if "Cannot assign requested address" in text:
            raise RouterError(f"cannot listen on {', '.join(endpoints)}: no such local "
                              "address") from None
        raise RouterError(f"cannot start the router on {', '.join(endpoints)}: "
                          f"{_short(exc)}") from None
    return session, endpoints[0] if endpoints else ""


def run_router(listen: Sequence[str] = (), connect: Sequence[str] = (), *,
               config_file: str | None = None, base: zenoh.Config | None = None,
               verbose: bool = False,
               stop: threading.Event | None = None,
               announce: Callable[[str], None] | None = None) -> int:
    """Run a router until `stop` is set (the caller wires SIGTERM/SIGINT to it); returns 0.

    `announce` receives the readiness line (default: print to stdout and flush).
    `base`: an already loaded config (credentials, TLS: muster/zenoh_access.py) used instead
    of reading `config_file`. Raises RouterError when the router cannot start.
    """
    init_logging("info" if verbose else "error")
    stop = stop or threading.Event()
    session, endpoint = open_router(listen, connect, config_file=config_file, base=base)
    try:
        line = f"{READY_PREFIX} {endpoint} {session.zid()}"
        (announce or (lambda text: print(text, flush=True)))(line)
        # A timed wait keeps the main thread responsive to signals on every platform.
        while not stop.wait(0.5):
            pass
    finally:
        session.close()
    return 0


def _listen_endpoints(config: zenoh.Config) -> list[str]:
    import json

    value = json.loads(config.get_json("listen/endpoints"))
    if isinstance(value, dict):
        value = value.get("router", [])
    return [str(v) for v in value]


def _short(exc: BaseException) -> str:
    text = str(exc)
    cut = text.find(" at /")
    return text[:cut] if cut > 0 else text

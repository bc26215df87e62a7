"""Zenoh configurations for muster processes, always built explicitly (docs/zenoh.md §2).

The defaults would listen on every interface and multicast-scout the LAN; muster never relies on
either: every process is a client of a router named by endpoint, and routers list their listen
and connect endpoints. Endpoints are checked here first so a typo gets a sentence, not a Rust
source location.
"""

from __future__ import annotations

import io
import json
import os
import re
import sys
from collections.abc import Iterable, Mapping
from typing import Any

import zenoh

DEFAULT_ROUTER_ENDPOINT = "tcp/127.0.0.1:7447"

# The lease a node announces: its router drops it (and its liveliness token) after this long
# without hearing from it. A SIGKILLed process is seen at once whatever the lease (its socket
# closes), so the lease is only for hangs and partitions: 2.5 s detects a SIGSTOPped agent in
# about 2.4 s, and leaves a starved 2-core machine 2.5 s to get a keep-alive through (one goes
# every lease / 4). Measured in docs/zenoh.md ("Lease").
DEFAULT_LEASE_MS = 2500
# A router is killed or restarted far more often than it freezes, and either closes its
# connections; its clients allow it a longer silence before they call the link cut.
ROUTER_LEASE_MS = 5000
PROTOCOLS = ("tcp", "udp", "tls", "quic", "ws", "unixsock-stream")

# proto/host:port, host = name, IPv4 or [IPv6]; optional ?metadata and #config suffixes.
_ENDPOINT_RE = re.compile(r"^(?P<proto>[a-z-]+)/(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+)"
                          r":(?P<port>[0-9]+)(?:[?#].*)?$")

# Zenoh's tokio runtimes (commons/zenoh-runtime): app, acc, tx, rx (2 workers) and net, each a
# pool of its own, 6 worker threads that wake on every sample, keep-alive and timer. A client
# with one link to its router needs none of that parallelism: every pool handed over to one
# worker of `app` (RON, read from ZENOH_RUNTIME when the process's first session opens).
# Measured in docs/zenoh.md ("Threads").
RUNTIME_ENV = "ZENOH_RUNTIME"
ONE_WORKER_RUNTIME = ("(app: (worker_threads: 1), acc: (handover: app), tx: (handover: app), "
                      "rx: (handover: app), net: (handover: app))")

_log_initialised = False


def use_one_worker_runtime() -> None:
    """Run this process's zenoh on one worker thread, unless ZENOH_RUNTIME says otherwise.

    Only the first session of a process reads it: call this before opening any."""
    os.environ.setdefault(RUNTIME_ENV, ONE_WORKER_RUNTIME)


class EndpointError(ValueError):
    """An endpoint string muster cannot use; the message says what is wrong."""


def check_endpoint(endpoint: str, *, allow_port_zero: bool = False) -> str:
    """Return `endpoint` if it looks like `tcp/127.0.0.1:7447`; raise EndpointError otherwise."""
    if endpoint.startswith("unixsock-stream/"):
        if len(endpoint) <= len("unixsock-stream/"):
            raise EndpointError(f"bad endpoint {endpoint!r}: missing socket path")
        return endpoint
    m = _ENDPOINT_RE.match(endpoint)
    if m is None:
        raise EndpointError(f"bad endpoint {endpoint!r}: expected PROTO/HOST:PORT, "
                            f"e.g. {DEFAULT_ROUTER_ENDPOINT}")
    if m["proto"] not in PROTOCOLS:
        raise EndpointError(f"bad endpoint {endpoint!r}: unknown protocol {m['proto']!r} "
                            f"(use one of {', '.join(PROTOCOLS)})")
    port = int(m["port"])
    if port > 65535 or (port == 0 and not allow_port_zero):
        raise EndpointError(f"bad endpoint {endpoint!r}: port must be 1-65535")
    return endpoint


def init_logging(level: str = "error") -> None:
    """Initialise zenoh's (Rust) logging once per process; RUST_LOG overrides `level`.

    Zenoh can only log to file descriptor 1 (docs/zenoh.md §9), where a muster process prints
    its readiness lines, `muster status --json` its JSON, and a refused handshake would add
    zenoh's ERROR lines. So zenoh gets descriptor 1 pointed at stderr (a child of `muster up`
    has both on its log file) and Python's sys.stdout moves to a copy of the real stdout
    (`_stdout_apart`). Only the first call in a process has an effect, as in zenoh itself.
    """
    global _log_initialised
    if not _log_initialised:
        _log_initialised = True
        _stdout_apart()
        zenoh.init_log_from_env_or(level)


def _stdout_apart() -> None:
    """Python's stdout on a new descriptor, descriptor 1 a copy of stderr (for zenoh's log).

    Only a process's own untouched stdout is moved: under pytest or any capture (sys.stdout
    replaced) nothing changes. Children that inherit descriptor 1 would write to stderr; every
    muster child is started with its stdout given explicitly (muster/children.py)."""
    out = sys.stdout
    if out is None or out is not sys.__stdout__ or not isinstance(out, io.TextIOWrapper):
        return
    try:
        if out.fileno() != 1:
            return
        out.flush()
        kept = os.dup(1)  # (not inheritable: a child never gets it)
        os.dup2(2, 1)
    except (OSError, ValueError):
        return  # no usable descriptors (closed, or not a file): leave them as they are
    moved = os.fdopen(kept, "w", encoding=out.encoding, errors=out.errors,
                      buffering=1 if out.line_buffering else -1)
    moved.reconfigure(write_through=out.write_through)
    sys.stdout = sys.__stdout__ = moved


def make_config(mode: str, *, listen: Iterable[str] = (), connect: Iterable[str] = (),
                extra: Mapping[str, Any] | None = None,
                base: zenoh.Config | None = None) -> zenoh.Config:
    """A zenoh.Config with mode, endpoints and multicast scouting off, plus `extra` settings
    given as {"path/in/config": python value}."""
    cfg = base if base is not None else zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))  # values are JSON5 text: '"client"'
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    # Zenoh 1.x puts every message over 3 KB into a 16 MB shared-memory pool that each process
    # creates and every local receiver maps: 16 MB of PSS per process, and the router and the
    # monitor mapped everybody's (260 MB each at 30 robots). muster's messages are small; the
    # pool buys nothing, so it is off, even under a router config file.
    cfg.insert_json5("transport/shared_memory/enabled", "false")
    for path, value in (extra or {}).items():
        cfg.insert_json5(path, json.dumps(value))
    return cfg


def client_config(connect: str | Iterable[str], *, lease_ms: int = DEFAULT_LEASE_MS,
                  connect_timeout_ms: int = 5000,
                  base: zenoh.Config | None = None) -> zenoh.Config:
    """Config of a muster client: connects to the given router(s), never listens.

    `lease_ms` bounds how long a frozen process keeps its liveliness token (~0.95 x lease,
    docs/zenoh.md §3); reconnection after a router restart is retried every 100 ms up to 1 s.
    `base` (a config file with credentials, TLS: muster/zenoh_access.py) is kept underneath;
    its connect endpoints are used when `connect` names none.
    """
    endpoints = [connect] if isinstance(connect, str) else list(connect)
    if not endpoints and base is not None:
        endpoints = _endpoints_in_file(base, "connect/endpoints", "client")
    if not endpoints:
        raise EndpointError("no router endpoint to connect to")
    for ep in endpoints:
        check_endpoint(ep)
    return make_config("client", connect=endpoints, extra={
        "connect/timeout_ms": connect_timeout_ms,
        "connect/exit_on_failure": True,
        "connect/retry": {"period_init_ms": 100, "period_max_ms": 1000,
                          "period_increase_factor": 2},
        "transport/link/tx/lease": lease_ms,
    }, base=base)


def router_config(listen: Iterable[str] = (), connect: Iterable[str] = (), *,
                  config_file: str | None = None, base: zenoh.Config | None = None,
                  lease_ms: int = ROUTER_LEASE_MS) -> zenoh.Config:
    """Config of a muster router. A config file (or `base`, already loaded) is the base;
    `listen`/`connect` given here replace its endpoints. Without any listen endpoint the router
    listens on DEFAULT_ROUTER_ENDPOINT (loopback only). Multicast scouting is always off."""
    listen, connect = list(listen), list(connect)
    for ep in listen:
        check_endpoint(ep)
    for ep in connect:
        check_endpoint(ep)
    if base is None and config_file:
        base = zenoh.Config.from_file(config_file)
    extra: dict[str, Any] = {}
    if base is not None:
        listen = listen or _endpoints_in_file(base, "listen/endpoints")
        connect = connect or _endpoints_in_file(base, "connect/endpoints")
    if base is None or not _set_in_file(base, "transport/link/tx/lease"):
        extra["transport/link/tx/lease"] = lease_ms
    if base is None or not _set_in_file(base, "scouting/delay"):
        # open() otherwise waits 500 ms for scouting results; with multicast off none come.
        extra["scouting/delay"] = 0
    return make_config("router", listen=listen or [DEFAULT_ROUTER_ENDPOINT], connect=connect,
                       extra=extra, base=base)


def _set_in_file(cfg: zenoh.Config, path: str) -> bool:
    """True when the loaded file changed `path` from zenoh's built-in default."""
    return cfg.get_json(path) != zenoh.Config().get_json(path)


def _endpoints_in_file(cfg: zenoh.Config, path: str, mode: str = "router") -> list[str]:
    # The built-in default is a per-mode map listening on all interfaces: never inherit it.
    if not _set_in_file(cfg, path):
        return []
    value = json.loads(cfg.get_json(path))
    if isinstance(value, dict):
        value = value.get(mode, [])
    return [str(v) for v in value]

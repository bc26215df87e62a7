"""Is anybody listening at a router endpoint? One TCP connect, before Zenoh is asked.

A Zenoh client retries a refused connection until its connect timeout, then reports "cannot
connect ... Timeout!"; a plain connect is refused at once when nothing listens on the port.
Only a refusal is an answer: anything else (a timeout, a filtered port, an endpoint that is not
tcp/) is left to Zenoh. The router sees a connection that closes before any handshake, which it
drops without a word.
"""

from __future__ import annotations

import socket


def tcp_address(endpoint: str) -> tuple[str, int] | None:
    """(host, port) of a `tcp/HOST:PORT[?...][#...]` endpoint; None for any other."""
    proto, _, address = endpoint.partition("/")
    host, _, port = address.split("#")[0].split("?")[0].rpartition(":")
    if proto != "tcp" or not host or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def refused(endpoint: str, timeout: float = 0.5) -> bool:
    """True when a TCP connection to the endpoint is refused (nobody listens there)."""
    address = tcp_address(endpoint)
    if address is None:
        return False
    try:
        socket.create_connection(address, timeout=timeout).close()
    except ConnectionRefusedError:
        return True
    except OSError:
        return False
    return False

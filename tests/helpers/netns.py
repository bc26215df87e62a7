"""Hosts for tests: Linux network namespaces joined by veth links (root only).

    with Hosts.star("mh1234", ["a", "b", "c"]) as hosts:   # b and c each linked to a
        hosts.addr("b")                  # 10.77.1.2, b's address on its link to a
        hosts.hub_addr("c")              # 10.77.2.1, a's address on its link to c
        hosts.exec_cmd("b", ["python", ...])   # ["ip", "netns", "exec", <ns of b>, ...]
        hosts.cut("c"); hosts.restore("c")     # c's link down / up (its address stays)

Every name the helper creates carries the given prefix (make it unique per test, e.g. with the
pid), so two runs never share a namespace; `close()` deletes the namespaces, which removes the
veths inside them. Processes started in a namespace keep it alive until they exit, so stop them
before `close()`. Each namespace is a fresh network stack: its own loopback, its own ports.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence

SUBNET = "10.77"  # 10.77.<link>.0/24, inside the namespaces only: no host route ever sees it


class NetnsUnavailable(Exception):
    """Network namespaces cannot be made here; the message says why (a skip reason)."""


def ip(*args: str) -> None:
    """Run `ip ARGS...`; raise CalledProcessError with its stderr on failure."""
    proc = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, ["ip", *args], proc.stdout,
                                            proc.stderr)


def why_unavailable() -> str | None:
    """None when this process can create network namespaces, else the reason."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    if shutil.which("ip") is None:
        return "iproute2's `ip` is not installed"
    return None


class Hosts:
    """A hub host linked by one veth pair to each other host (a star of namespaces)."""

    def __init__(self, prefix: str, names: Sequence[str]) -> None:
        self.prefix, self.names = prefix, list(names)
        self.hub = self.names[0]
        self.created: list[str] = []
        self._link: dict[str, int] = {n: i for i, n in enumerate(self.names[1:], start=1)}

    @classmethod
    def star(cls, prefix: str, names: Sequence[str]) -> "Hosts":
        """Create the namespaces and links; raise NetnsUnavailable if the kernel refuses."""
        reason = why_unavailable()
        if reason:
            raise NetnsUnavailable(reason)
        hosts = cls(prefix, names)
        try:
            hosts._build()
        except subprocess.CalledProcessError as exc:
            hosts.close()
            raise NetnsUnavailable(f"{' '.join(exc.cmd)}: {exc.stderr.strip()}") from None
        return hosts

    def ns(self, host: str) -> str:
        return f"{self.prefix}{host}"

    def _veth(self, host: str, side: str) -> str:
        # Interface names are at most 15 characters: prefix + link number + side.
        return f"{self.prefix}{self._link[host]}{side}"

    def addr(self, host: str) -> str:
        """The address of `host` (not the hub) on its link to the hub."""
        return f"{SUBNET}.{self._link[host]}.2"

    def hub_addr(self, host: str) -> str:
        """The hub's address on its link to `host`."""
        return f"{SUBNET}.{self._link[host]}.1"

    def _build(self) -> None:
        for host in self.names:
            ip("netns", "add", self.ns(host))
            self.created.append(self.ns(host))
            ip("-n", self.ns(host), "link", "set", "lo", "up")
        for host in self.names[1:]:
            hub_end, host_end = self._veth(host, "h"), self._veth(host, "x")
            ip("link", "add", hub_end, "type", "veth", "peer", "name", host_end)
            ip("link", "set", hub_end, "netns", self.ns(self.hub))
            ip("link", "set", host_end, "netns", self.ns(host))
            ip("-n", self.ns(self.hub), "addr", "add", f"{self.hub_addr(host)}/24", "dev",
               hub_end)
            ip("-n", self.ns(host), "addr", "add", f"{self.addr(host)}/24", "dev", host_end)
            ip("-n", self.ns(self.hub), "link", "set", hub_end, "up")
            ip("-n", self.ns(host), "link", "set", host_end, "up")

    def exec_cmd(self, host: str, cmd: Sequence[str]) -> list[str]:
        """`cmd` run inside `host`'s namespace (ip netns exec execs it: same pid)."""
        return ["ip", "netns", "exec", self.ns(host), *cmd]

    def cut(self, host: str) -> None:
        """Take `host`'s link to the hub down: no carrier on either end, sockets stay open."""
        ip("-n", self.ns(host), "link", "set", self._veth(host, "x"), "down")

    def restore(self, host: str) -> None:
        """Bring the link back up (IPv4 addresses survive a link going down)."""
        ip("-n", self.ns(host), "link", "set", self._veth(host, "x"), "up")

    def close(self) -> None:
        """Delete every namespace this helper created (their veths go with them)."""
        for ns in reversed(self.created):
            try:
                ip("netns", "del", ns)
            except subprocess.CalledProcessError:
                pass
        self.created.clear()

"""Child processes for tests: free ports, spawn with readiness, cleanup by process group.

Usage (through the `procs` fixture of tests/conftest.py):

    def test_something(procs):
        port = free_port()
        child = procs.spawn([sys.executable, "-m", "muster", "router",
                             "--listen", f"tcp/127.0.0.1:{port}"], ready="ROUTER_READY")
        ...                       # child.match is the readiness re.Match
        child.kill()              # SIGKILL its whole process group (a crash)
        assert child.wait(5) == -9

Every child runs in its own session/process group (start_new_session=True), so stopping it stops
whatever it started in that group. Each child also carries MUSTER_TEST_TAG=<unique> in its
environment, which its descendants inherit even when they start their own process group; at
teardown `ProcessGroup.stop_all` SIGTERMs every group, SIGKILLs what is left after a grace
period, then looks for any process still carrying the tag, kills it by pid and reports it, so a
test that leaks a grandchild fails instead of leaving it running.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TAG_VAR = "MUSTER_TEST_TAG"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago (bind to port 0, read, release)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def free_endpoint() -> str:
    """`tcp/127.0.0.1:<free port>`."""
    return f"tcp/127.0.0.1:{free_port()}"


class ReadyTimeout(AssertionError):
    """The child did not print its readiness line in time (or exited first)."""


class StillRunning(AssertionError):
    """The child did not exit within the wait (the message has its output and stacks)."""


@dataclass
class Child:
    """A spawned process: its Popen, and every line it printed so far (stdout and stderr)."""

    name: str
    cmd: list[str]
    popen: subprocess.Popen
    stdout_lines: list[str] = field(default_factory=list)
    stderr_lines: list[str] = field(default_factory=list)
    match: re.Match | None = None  # the readiness match, when spawned with `ready=`
    _cond: threading.Condition = field(default_factory=threading.Condition)
    _readers: list[threading.Thread] = field(default_factory=list)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def pgid(self) -> int:
        return self.popen.pid  # leader of its own session (start_new_session=True)

    def output(self) -> str:
        """Everything printed so far, stdout then stderr."""
        with self._cond:
            return "".join(self.stdout_lines) + "".join(self.stderr_lines)

    def wait_for(self, pattern: str | re.Pattern, timeout: float = 10.0) -> re.Match:
        """Wait until a line (stdout or stderr) matches `pattern` (re.search); return the match.

        Raises ReadyTimeout if the timeout passes or the child's output ends first."""
        regex = re.compile(pattern) if isinstance(pattern, str) else pattern
        deadline = time.monotonic() + timeout
        seen = [0, 0]  # per stream: both grow while we wait
        with self._cond:
            while True:
                for i, lines in enumerate((self.stdout_lines, self.stderr_lines)):
                    for line in lines[seen[i]:]:
                        found = regex.search(line)
                        if found:
                            return found
                    seen[i] = len(lines)
                left = deadline - time.monotonic()
                ended = not any(t.is_alive() for t in self._readers)
                if left <= 0 or ended:
                    break
                self._cond.wait(min(left, 0.5))
        if ended:  # output closed: the child is exiting; let it report its code
            try:
                self.popen.wait(min(max(left, 0.0), 2.0))
            except subprocess.TimeoutExpired:
                pass
            what = "output ended"
        else:
            what = f"no line matching within {timeout}s"
        raise ReadyTimeout(f"{self.name}: {what} (pattern {regex.pattern!r}, exit code "
                           f"{self.popen.poll()}); output:\n{self.output()}")

    def signal(self, sig: int) -> None:
        """Send `sig` to the child's whole process group (no-op if it is gone)."""
        try:
            os.killpg(self.pgid, sig)
        except ProcessLookupError:
            pass

    def terminate(self) -> None:
        self.signal(signal.SIGTERM)

    def kill(self) -> None:
        self.signal(signal.SIGKILL)

    def wait(self, timeout: float = 10.0) -> int:
        """Wait for the child to exit; returns its exit code (negative: killed by that signal).

        A child still running after `timeout` fails the test with its output and, for a muster
        process, every thread's stack (SIGUSR1 makes it print them, see muster/cli.py)."""
        try:
            rc = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            raise StillRunning(f"{self.name}: still running {timeout}s later; "
                                 f"output:\n{self._stacks()}") from None
        # Collect the last output; bounded, since a descendant may still hold the pipes open.
        deadline = time.monotonic() + 1.0
        for reader in self._readers:
            reader.join(max(0.0, deadline - time.monotonic()))
        return rc

    def _stacks(self) -> str:
        """Ask a running child for its threads' stacks; its output once they are printed."""
        with self._cond:
            before = len(self.stderr_lines)
        try:
            os.kill(self.pid, signal.SIGUSR1)
        except ProcessLookupError:
            return self.output()
        deadline = time.monotonic() + 3.0
        with self._cond:  # wait for the dump's "Current thread" header, then for the rest
            while time.monotonic() < deadline and not any(
                    line.startswith("Current thread") for line in self.stderr_lines[before:]):
                self._cond.wait(0.2)
            self._cond.wait(0.3)
        return self.output()

    def _read(self, stream, sink: list[str]) -> None:
        for line in iter(stream.readline, ""):
            with self._cond:
                sink.append(line)
                self._cond.notify_all()
        stream.close()
        with self._cond:
            self._cond.notify_all()


class ProcessGroup:
    """Spawns children and guarantees they are all gone at `stop_all()`."""

    def __init__(self) -> None:
        self.children: list[Child] = []
        self.tag = uuid.uuid4().hex

    def spawn(self, cmd: Sequence[str], *, ready: str | re.Pattern | None = None,
              timeout: float = 10.0, env: dict[str, str] | None = None,
              cwd: str | os.PathLike = REPO, name: str | None = None,
              stdin: int | None = subprocess.DEVNULL) -> Child:
        """Start `cmd` in its own process group; with `ready`, wait for a matching output line.

        `env` entries are added to (not substituted for) the current environment. Output is
        read by daemon threads into `child.stdout_lines` / `child.stderr_lines`.
        """
        full_env = dict(os.environ)
        full_env.update({"PYTHONUNBUFFERED": "1", "NO_COLOR": "1", TAG_VAR: self.tag})
        full_env.update(env or {})
        popen = subprocess.Popen(list(cmd), cwd=cwd, env=full_env, stdin=stdin,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 bufsize=1, start_new_session=True)
        child = Child(name or Path(cmd[0]).name + " " + " ".join(cmd[1:4]), list(cmd), popen)
        self.children.append(child)
        for stream, sink in ((popen.stdout, child.stdout_lines),
                             (popen.stderr, child.stderr_lines)):
            reader = threading.Thread(target=child._read, args=(stream, sink), daemon=True)
            reader.start()
            child._readers.append(reader)
        if ready is not None:
            child.match = child.wait_for(ready, timeout)
        return child

    def python(self, *args: str, **kwargs) -> Child:
        """spawn([sys.executable, *args], ...)."""
        return self.spawn([sys.executable, *args], **kwargs)

    def stop_all(self, grace: float = 5.0) -> list[str]:
        """SIGTERM every group, SIGKILL what survives `grace` seconds, kill tagged leftovers.

        Returns a description of every process that had to be killed after the groups were
        stopped (empty when the children cleaned up after themselves)."""
        for child in self.children:
            if child.popen.poll() is None:
                child.terminate()
        deadline = time.monotonic() + grace
        for child in self.children:
            try:
                child.popen.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.kill()
                child.popen.wait(5)
        for child in self.children:
            child.kill()  # anything else left in the group (children that did not exit)
        leftovers = []
        for pid, cmdline in tagged_processes(self.tag):
            leftovers.append(f"pid {pid}: {cmdline}")
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        return leftovers


def tagged_processes(tag: str) -> Iterable[tuple[int, str]]:
    """(pid, command line) of every live process whose environment has MUSTER_TEST_TAG=tag."""
    needle = f"{TAG_VAR}={tag}".encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if needle not in (entry / "environ").read_bytes().split(b"\0"):
                continue
            status = (entry / "stat").read_text()
            if status.rsplit(")", 1)[-1].split()[0] == "Z":
                continue  # a zombie is already dead; its parent will reap it
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
        yield int(entry.name), cmdline.strip()


@dataclass(frozen=True)
class RouterProc:
    """A `muster router` child: its endpoint, zenoh id and process."""

    endpoint: str
    zid: str
    child: Child


def start_router(procs: ProcessGroup, endpoint: str | None = None,
                 timeout: float = 10.0) -> RouterProc:
    """Start `python -m muster router --listen <endpoint>` and wait for ROUTER_READY.

    Without `endpoint`, a free port is picked; if another process takes it first (the router
    then exits with "address already in use"), a new port is tried, up to three times."""
    for attempt in range(3):
        listen = endpoint or free_endpoint()
        try:
            child = procs.python("-m", "muster", "router", "--listen", listen,
                                 ready=r"^ROUTER_READY (\S+) (\S+)", timeout=timeout,
                                 name="router")
        except ReadyTimeout as exc:
            if endpoint is None and attempt < 2 and "address already in use" in str(exc):
                continue
            raise
        assert child.match is not None
        return RouterProc(child.match.group(1), child.match.group(2), child)
    raise AssertionError("unreachable")

"""The process helpers other tests rely on: readiness, group cleanup, leak detection."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time

import pytest

from tests.helpers.procs import ProcessGroup, ReadyTimeout, free_port, tagged_processes

PY = sys.executable


def test_free_port_can_be_bound():
    port = free_port()
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", port))


def test_spawn_waits_for_the_readiness_line_on_stdout_or_stderr():
    group = ProcessGroup()
    try:
        out = group.spawn([PY, "-c", "import sys; print('noise'); print('READY 42', flush=True);"
                                     "sys.stdin.read()"], ready=r"READY (\d+)", stdin=None)
        assert out.match.group(1) == "42" and out.pid == out.pgid
        err = group.spawn([PY, "-c", "import sys, time; print('UP', file=sys.stderr, flush=True);"
                                     "time.sleep(30)"], ready="^UP")
        assert err.stderr_lines == ["UP\n"]
    finally:
        assert group.stop_all(grace=2) == []


def test_readiness_timeout_and_early_exit_say_what_happened():
    group = ProcessGroup()
    try:
        started = time.monotonic()
        with pytest.raises(ReadyTimeout, match="exit code 3"):
            group.spawn([PY, "-c", "print('bye'); raise SystemExit(3)"], ready="READY",
                        timeout=10)
        assert time.monotonic() - started < 5  # an exited child is not waited for
        with pytest.raises(ReadyTimeout, match="within 0.3s"):
            group.spawn([PY, "-c", "import time; time.sleep(30)"], ready="READY", timeout=0.3)
    finally:
        assert group.stop_all(grace=2) == []


def test_stop_all_kills_a_child_that_ignores_sigterm():
    group = ProcessGroup()
    child = group.spawn([PY, "-c", "import signal, time; signal.signal(signal.SIGTERM, "
                                   "signal.SIG_IGN); print('READY', flush=True); time.sleep(60)"],
                        ready="READY")
    assert group.stop_all(grace=0.5) == []
    assert child.popen.returncode == -signal.SIGKILL


def test_stop_all_finds_and_kills_a_leaked_grandchild():
    group = ProcessGroup()
    # The child starts a grandchild in a session of its own (out of the child's group), then exits.
    script = ("import subprocess, sys; p = subprocess.Popen([sys.executable, '-c', "
              "'import time; time.sleep(60)'], start_new_session=True); print('READY', p.pid, "
              "flush=True)")
    child = group.spawn([PY, "-c", script], ready=r"READY (\d+)")
    grandchild = int(child.match.group(1))
    assert child.wait(10) == 0
    leftovers = group.stop_all(grace=1)
    assert len(leftovers) == 1 and leftovers[0].startswith(f"pid {grandchild}:")
    deadline = time.monotonic() + 5
    while any(True for _ in tagged_processes(group.tag)) and time.monotonic() < deadline:
        time.sleep(0.01)  # re-check every 10 ms until the kill has landed (bounded)
    assert list(tagged_processes(group.tag)) == []


def test_a_muster_process_that_does_not_exit_in_time_fails_with_its_stacks():
    group = ProcessGroup()
    try:
        router = group.python("-m", "muster", "router", "--listen", f"tcp/127.0.0.1:{free_port()}",
                              ready="ROUTER_READY", name="router")
        with pytest.raises(AssertionError, match="router: still running 0.2s later") as failed:
            router.wait(0.2)
        # SIGUSR1 printed every thread's stack (muster/cli.py) and did not stop the process.
        assert "most recent call first" in str(failed.value)
        assert "protocol/router.py" in str(failed.value)
        assert router.popen.poll() is None
    finally:
        assert group.stop_all(grace=5) == []


def test_the_suite_and_its_children_run_under_the_memory_cap():
    from tests.conftest import MEMORY_CAP
    done = subprocess.run([PY, "-c", "import resource; print(resource.getrlimit("
                                     "resource.RLIMIT_AS)[0])"], capture_output=True, text=True)
    assert 0 < int(done.stdout) <= MEMORY_CAP

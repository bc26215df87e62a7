"""`muster watch` / `status` with no run going answer "no active run" at once, from the run
directory alone (runs/ empty, the latest run's launcher gone, or its run_end logged), and a
router nobody listens at is reported without waiting for Zenoh's connect timeout.

The answer is timed in process (CliRunner): the bound is on what the command does, not on
Python's start-up, which a loaded 2-core machine stretches past a second by itself. One
subprocess per command checks what a shell sees (exit 2, the message, no traceback)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from muster import cli
from muster.active_run import active_run, logged_end
from muster.errors import UsageError
from tests.helpers.procs import REPO, free_endpoint
from tests.muster.fake_runs import dead_pid, write_run

ANSWER_WITHIN = 1.0  # s (the bound; it took 6 s: Zenoh's 5 s connect timeout)


def muster_timed(*args: str, cwd: Path) -> tuple[Result, float]:
    """`muster ARGS` in process, from `cwd` (where runs/ is looked for), and how long it took."""
    here = os.getcwd()
    os.chdir(cwd)
    try:
        t0 = time.monotonic()
        done = CliRunner().invoke(cli.build(args[0]), list(args))
        return done, time.monotonic() - t0
    finally:
        os.chdir(here)


def muster_process(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "muster", *args], cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(REPO)}, text=True,
                          capture_output=True, timeout=60)


def _ended(wall: float) -> list[dict]:
    return [{"kind": "run_start", "t": 0.0, "wall": wall - 30},
            {"kind": "run_end", "t": 20.0, "achieved": True, "wall": wall},
            {"kind": "messages", "t": 20.0, "counts": {}, "wall": wall + 0.1}]


@pytest.mark.parametrize("command", ["watch", "status"])
def test_without_a_run_the_answer_is_no_active_run_within_a_second(tmp_path, command) -> None:
    (tmp_path / "runs").mkdir()
    done, took = muster_timed(command, cwd=tmp_path)
    assert done.exit_code == 2 and "no active run in runs/ (no run there yet" in done.output
    assert took < ANSWER_WITHIN and "Traceback" not in done.output

    # The latest run ended: its router's endpoint (nobody there) is not even tried.
    write_run(tmp_path / "runs" / "smoke-1", launcher_pid=os.getpid(), events=_ended(
        time.time() - 60), router=free_endpoint())
    done, took = muster_timed(command, cwd=tmp_path)
    assert done.exit_code == 2, done.output
    assert "no active run in runs/ (latest: runs/smoke-1, ended at " in done.output
    assert took < ANSWER_WITHIN and "Traceback" not in done.output


def test_a_run_whose_launcher_is_gone_is_over_and_says_since_when(tmp_path) -> None:
    now = time.time()
    rd = write_run(tmp_path / "r", launcher_pid=dead_pid(),
                   events=[{"kind": "run_start", "t": 0.0, "wall": now - 5}])
    with pytest.raises(UsageError, match=r"no active run in .*r: its launcher \(pid \d+\) is "
                                         r"gone; last heard at \d{4}-\d\d-\d\d "):
        active_run(rd)
    # A live process standing for the launcher, which started before the run was recorded.
    write_run(rd, launcher_pid=os.getpid(), events=[{"kind": "run_start", "t": 0.0}])
    assert active_run(rd)[1].launcher_pid == os.getpid()
    # ... but a pid recorded before its present process started is another process's.
    write_run(rd, launcher_pid=os.getpid(), started=now - 3600)
    with pytest.raises(UsageError, match="is gone"):
        active_run(rd)


def test_run_end_counts_unless_a_restarted_monitor_went_on() -> None:
    assert logged_end(_ended(100.0)).wall == 100.0
    assert logged_end([*_ended(100.0), {"kind": "monitor_restart", "t": 21.0}]) is None
    assert logged_end([{"kind": "run_start", "t": 0.0}]) is None


@pytest.mark.parametrize("command", ["watch", "status"])
def test_an_endpoint_nobody_listens_at_is_refused_at_once(tmp_path, command) -> None:
    endpoint = free_endpoint()
    done, took = muster_timed(command, "--connect", endpoint, "--mission", "smoke",
                              cwd=tmp_path)
    assert done.exit_code == 2 and f"nobody listens at {endpoint}" in done.output
    assert took < ANSWER_WITHIN and "Traceback" not in done.output


@pytest.mark.parametrize("command", ["watch", "status"])
def test_a_shell_sees_exit_2_and_the_sentence(tmp_path, command) -> None:
    (tmp_path / "runs").mkdir()
    done = muster_process(command, cwd=tmp_path)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == ("muster: error: no active run in runs/ (no run there yet; start one "
                           "with `muster up MISSION`)\n")

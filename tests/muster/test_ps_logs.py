"""`muster ps` and `muster logs` on a run directory the test writes, whose processes are
children it spawns (stopped by process group at the end by the `procs` fixture)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from muster import cli
from muster.procfs import read_cmdline, read_stat
from muster.run_logs import copy_from, tail_start
from muster.run_ps import ps_rows
from muster.rundir import RunDir
from tests.helpers.procs import REPO
from tests.muster.fake_runs import dead_pid, proc, write_run

STAY = "import sys; print('UP', flush=True); sys.stdin.read()"  # lives until stdin closes


def _state(pid: int, want: str, timeout: float = 5.0) -> str:
    """The kernel's state letter of `pid` once it is `want` (a signal lands asynchronously)."""
    deadline = time.monotonic() + timeout
    while (s := read_stat(pid).state) != want and time.monotonic() < deadline:
        time.sleep(0.01)
    return s


def test_ps_tells_running_stopped_killed_exited_and_a_reused_pid(procs, tmp_path) -> None:
    agent = procs.python("-c", STAY, ready="UP", stdin=subprocess.PIPE)
    argv = list(read_cmdline(agent.pid))
    now = time.time()
    run = write_run(tmp_path / "run", launcher_pid=os.getpid(), processes=[
        proc("r1", "agent", agent.pid, argv, tmp_path / "run"),
        proc("r2", "agent", dead_pid(), ["x"], tmp_path / "run", started=now - 20),
        proc("r10", "agent", dead_pid(), ["x"], tmp_path / "run", started=now - 20),
        # pytest's own pid, recorded as if started an hour ago: a later process holds it now
        proc("world", "world", os.getpid(), ["x"], tmp_path / "run", started=now - 3600),
    ], events=[{"kind": "robot_killed", "robot": "r2", "t": 4.0, "wall": now - 10},
               {"kind": "robot_killed", "robot": "r10", "t": 1.0, "wall": now - 30}])
    rd = RunDir(run)
    rows = {r.name: r for r in ps_rows(rd, rd.read_table())}
    assert [r.name for r in ps_rows(rd, rd.read_table())] == ["world", "r1", "r2", "r10"]
    assert rows["r1"].state in ("sleeping", "running") and rows["r1"].pid == agent.pid
    assert rows["r1"].pss_mb > 1.0 and rows["r1"].cpu_seconds >= 0.0
    assert 0.0 <= rows["r1"].cpu_percent <= 200.0
    assert rows["r2"].state == "killed"  # the run logged its kill after it started
    assert rows["r10"].state == "exited"  # the kill logged was of an earlier r10
    assert rows["world"].state == "exited" and rows["world"].pss_mb is None

    agent.signal(signal.SIGSTOP)
    assert _state(agent.pid, "T") == "T"
    done = CliRunner().invoke(cli.build("ps"), ["ps", "--run-dir", str(run), "--json"])
    agent.signal(signal.SIGCONT)
    assert done.exit_code == 0, done.output
    report = json.loads(done.output)
    assert report["state"] == "running" and report["launcher"]["running"] is True
    assert {p["name"]: p["state"] for p in report["processes"]}["r1"] == "stopped (SIGSTOP)"

    agent.popen.stdin.close()
    assert agent.wait(10) == 0
    rows = {r.name: r for r in ps_rows(rd, rd.read_table())}
    assert rows["r1"].state == "exited"
    done = CliRunner().invoke(cli.build("ps"), ["ps", "--run-dir", str(run)])
    assert done.exit_code == 0 and "r1" in done.output and "exited" in done.output


def test_tail_starts_at_the_last_lines_with_or_without_a_final_newline(tmp_path) -> None:
    f = tmp_path / "x.log"
    for text in (b"a\nbb\nccc\n", b"a\nbb\nccc"):
        f.write_bytes(text)
        got = []
        for n in (0, 1, 2, 3, 9):
            chunks: list[bytes] = []
            copy_from(f, tail_start(f, n), chunks.append)
            got.append(b"".join(chunks))
        assert got == [b"", text[5:], text[2:], text, text]


def test_tail_lines_are_the_last_lines_as_text(tmp_path) -> None:
    from muster.run_logs import tail_lines

    f = tmp_path / "x.log"
    f.write_bytes("a\nbé\nccc\n".encode())
    assert tail_lines(f, 2) == ["bé", "ccc"] and tail_lines(f, 9) == ["a", "bé", "ccc"]
    assert tail_lines(tmp_path / "none.log", 3) == []


def test_logs_prints_a_log_its_end_and_names_the_logs_there_are(tmp_path) -> None:
    run = write_run(tmp_path / "run", launcher_pid=dead_pid())
    (run / "logs" / "r1.log").write_text("".join(f"line {i}\n" for i in range(50)))
    (run / "logs" / "world.log").write_text("WORLD_READY\n")
    runner = CliRunner()
    done = runner.invoke(cli.build("logs"), ["logs", "r1", "--run-dir", str(run),
                                             "--tail", "2"])
    assert done.exit_code == 0 and done.output == "line 48\nline 49\n"
    done = runner.invoke(cli.build("logs"), ["logs", "r9", "--run-dir", str(run)])
    assert done.exit_code == 2
    assert f"no log 'r9' in {run / 'logs'} (there are: r1, world)" in done.output


def test_logs_follow_prints_what_comes_and_ends_with_the_run(procs, tmp_path) -> None:
    run = tmp_path / "run"
    log = run / "logs" / "r1.log"
    # The launcher stand-in appends a line when told to (a line on its stdin), then exits.
    launcher = procs.python("-c", "import sys; print('UP', flush=True); sys.stdin.readline(); "
                            f"open({str(log)!r}, 'a').write('late line\\n')", ready="UP",
                            stdin=subprocess.PIPE)
    write_run(run, launcher_pid=launcher.pid)
    log.write_text("early line\n")
    follower = procs.spawn([sys.executable, "-m", "muster", "logs", "r1", "-f", "--run-dir",
                            str(run)], ready="early line", env={"PYTHONPATH": str(REPO)})
    launcher.popen.stdin.write("go\n")
    launcher.popen.stdin.flush()
    follower.wait_for("late line")
    assert launcher.wait(10) == 0
    assert follower.wait(10) == 0  # the run is over: it stops by itself
    assert follower.output() == "early line\nlate line\n"

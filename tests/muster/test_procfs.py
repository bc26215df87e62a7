"""/proc readings of muster.procfs, and the test that a recorded pid is still its process."""

from __future__ import annotations

import os
import time

from muster.procfs import ProcStat, is_recorded, parse_stat, read_cmdline, read_stat
from tests.muster.fake_runs import dead_pid

# A stat line whose command name holds a space and a parenthesis (proc(5): comm is in parens).
STAT = ("4242 (muster (r1) x) T 1 4242 4242 0 -1 4194560 100 0 0 0 250 50 0 0 20 0 9 0 "
        "12345 1000 300 18446744073709551615 1 1 0 0 0 0 0 0 0 0 0 0 17 1 0 0 0 0 0")


def test_a_stat_line_gives_state_cpu_and_start() -> None:
    s = parse_stat(STAT, btime=1_000_000.0, tick=100)
    assert s.state == "T" and s.state_name == "stopped (SIGSTOP)"
    assert s.cpu_seconds == 3.0  # utime 250 + stime 50 ticks
    assert s.start_wall == 1_000_123.45  # starttime 12345 ticks after boot


def test_a_pid_is_its_recorded_process_only_if_it_started_by_then_running_that_argv() -> None:
    s = ProcStat("S", start_wall=1000.0, cpu_seconds=0.0)
    argv = ("python", "-m", "muster", "agent", "--id", "r1")
    assert is_recorded(s, started=1000.5, argv=argv, cmdline=argv)
    assert not is_recorded(s, started=990.0, argv=argv, cmdline=argv)  # started later: reused
    assert not is_recorded(s, started=1000.5, argv=argv, cmdline=("sleep", "60"))
    assert is_recorded(s, started=1000.5, argv=argv, cmdline=())  # a zombie keeps no argv
    assert is_recorded(s, started=0.0)  # nothing recorded to compare


def test_this_process_reads_as_itself_and_a_dead_one_as_nothing() -> None:
    me = read_stat(os.getpid())
    assert me is not None and me.state == "R" and me.start_wall <= time.time()
    assert read_stat(dead_pid()) is None and read_cmdline(dead_pid()) is None
    assert is_recorded(me, started=time.time(), argv=tuple(read_cmdline(os.getpid())),
                       cmdline=read_cmdline(os.getpid()))

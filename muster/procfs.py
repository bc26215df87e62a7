"""What Linux says about one process (/proc/PID/stat, /proc/PID/cmdline), and whether it is
still the process a run recorded.

A pid is reused once its process is gone, so "pid 4242 exists" does not mean the run's robot
still runs: whatever holds that pid now started after the recorded process ended, hence after
it was recorded. A process is the recorded one when it started no later than the time recorded
for it (plus the rounding of the kernel's boot time) and, when its command line can be read,
runs the recorded argv.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
# s: /proc/stat's btime is whole seconds, so a start time read from /proc is off by up to 1 s.
START_SLACK = 2.0

# /proc/PID/stat's state letter -> what `muster ps` shows.
STATES = {"R": "running", "S": "sleeping", "D": "sleeping", "I": "sleeping", "W": "running",
          "T": "stopped (SIGSTOP)", "t": "stopped (traced)", "Z": "zombie", "X": "exited",
          "x": "exited", "P": "sleeping"}


@dataclass(frozen=True)
class ProcStat:
    """The fields of /proc/PID/stat muster reads."""

    state: str  # the kernel's letter (R, S, D, T, Z, ...)
    start_wall: float  # unix s it started
    cpu_seconds: float  # user + system

    @property
    def state_name(self) -> str:
        return STATES.get(self.state, self.state)


def boot_time() -> float:
    """Unix s the machine booted (/proc/stat btime)."""
    for line in Path("/proc/stat").read_text(encoding="ascii").splitlines():
        if line.startswith("btime "):
            return float(line.split()[1])
    raise OSError("/proc/stat has no btime")


def parse_stat(text: str, btime: float, tick: float = _TICK) -> ProcStat:
    """A /proc/PID/stat line; the command name in parentheses may hold spaces and ')'."""
    fields = text.rsplit(")", 1)[1].split()
    # fields[0] is field 3 of proc(5): state; utime 14, stime 15, starttime 22
    return ProcStat(state=fields[0], start_wall=btime + int(fields[19]) / tick,
                    cpu_seconds=(int(fields[11]) + int(fields[12])) / tick)


def read_stat(pid: int) -> ProcStat | None:
    """/proc/PID/stat, or None when there is no such process (or it cannot be read)."""
    try:
        return parse_stat(Path(f"/proc/{pid}/stat").read_text(encoding="ascii",
                                                              errors="replace"), boot_time())
    except (OSError, ValueError, IndexError):
        return None


def read_cmdline(pid: int) -> tuple[str, ...] | None:
    """The argv `pid` runs; None when unreadable, () for a zombie (the kernel keeps none)."""
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return None
    return tuple(a.decode(errors="replace") for a in raw.split(b"\0")[:-1])


def is_recorded(stat: ProcStat, started: float, argv: tuple[str, ...] | None = None,
                cmdline: tuple[str, ...] | None = None) -> bool:
    """Whether a live process with `stat` (and `cmdline`) is the one recorded as started at
    `started` (unix s; 0 when unknown) running `argv`."""
    if started > 0 and stat.start_wall > started + START_SLACK:
        return False  # it started after the recorded one: the pid was reused
    if argv and cmdline:  # (a zombie has no command line left to compare)
        return tuple(cmdline) == tuple(argv)
    return True


def recorded_stat(pid: int, started: float,
                  argv: tuple[str, ...] | None = None) -> ProcStat | None:
    """/proc/PID/stat when `pid` is still the recorded process, else None."""
    stat = read_stat(pid)
    if stat is None or not is_recorded(stat, started, argv, read_cmdline(pid) if argv else None):
        return None
    return stat

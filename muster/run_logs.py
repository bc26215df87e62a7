"""`muster logs NAME`: a process's log in a run directory (logs/NAME.log), its end, and
following it as it grows until the run is over.

Logs are copied as bytes: a process's output is whatever it printed, and a line cut by a crash
or a multibyte character split across two reads must come out as it went in.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

from .errors import UsageError
from .rundir import RunDir

BLOCK = 64 * 1024
FOLLOW_POLL = 0.2  # s between looks at a followed log (a file has nothing to wait on)


def log_names(rd: RunDir) -> list[str]:
    """The names with a log in the run directory, sorted."""
    logs = rd.path / "logs"
    return sorted(p.stem for p in logs.glob("*.log")) if logs.is_dir() else []


def log_path(rd: RunDir, name: str) -> Path:
    """logs/NAME.log; UsageError naming the logs there are when there is none for `name`."""
    path = rd.log(name)
    if path.is_file():
        return path
    names = log_names(rd)
    if not names:
        raise UsageError(f"{rd.path}: no logs/ with any log in it (not a `muster up` run "
                         "directory?)")
    raise UsageError(f"no log {name!r} in {rd.path / 'logs'} (there are: {', '.join(names)})")


def tail_start(path: Path, lines: int) -> int:
    """The offset where the last `lines` lines of the file begin (0 for the whole file)."""
    with open(path, "rb") as fh:
        end = fh.seek(0, os.SEEK_END)
        if lines <= 0:
            return end
        pos, seen = end, 0
        # A final newline ends the last line; it does not start another one.
        fh.seek(max(0, end - 1))
        skip_last = fh.read(1) == b"\n"
        while pos > 0:
            step = min(BLOCK, pos)
            pos -= step
            fh.seek(pos)
            chunk = fh.read(step)
            if skip_last and pos + step == end:
                chunk = chunk[:-1]
            i = len(chunk)
            while True:
                i = chunk.rfind(b"\n", 0, i)
                if i < 0:
                    break
                seen += 1
                if seen == lines:
                    return pos + i + 1
        return 0


def tail_lines(path: Path, lines: int) -> list[str]:
    """The last `lines` lines of a log as text ([] when there is no such file): what the live
    view shows in a robot's or a task's details."""
    try:
        start = tail_start(path, lines)
        with open(path, "rb") as fh:
            fh.seek(start)
            data = fh.read()
    except OSError:
        return []
    return data.decode("utf-8", "replace").splitlines()


def copy_from(path: Path, offset: int, write: Callable[[bytes], object]) -> int:
    """Write what the file holds from `offset` on; the new offset. A file cut shorter than
    `offset` (rewritten) is read from its start again."""
    with open(path, "rb") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size < offset:
            offset = 0
        fh.seek(offset)
        while True:
            chunk = fh.read(BLOCK)
            if not chunk:
                return fh.tell()
            write(chunk)


def follow(path: Path, offset: int, write: Callable[[bytes], object],
           over: Callable[[], bool], poll: float = FOLLOW_POLL) -> int:
    """Copy the file from `offset` and whatever is appended to it, until `over()` turns true;
    then what was written before it did, and return the final offset."""
    while True:
        done = over()  # asked before the read, so the last read sees everything written
        offset = copy_from(path, offset, write)
        if done:
            return offset
        time.sleep(poll)

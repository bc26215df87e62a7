"""The last lines of a log file, read from its end (a run's logs grow to megabytes)."""

from __future__ import annotations

from pathlib import Path

CHUNK = 64 * 1024


def tail(path: Path, lines: int) -> list[str]:
    """The last `lines` lines of `path` ([] when it does not exist)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            size = fh.tell()
            data = b""
            pos = size
            while pos > 0 and data.count(b"\n") <= lines:
                step = min(CHUNK, pos)
                pos -= step
                fh.seek(pos)
                data = fh.read(step) + data
    except OSError:
        return []
    return data.decode("utf-8", "replace").splitlines()[-lines:] if lines > 0 else []

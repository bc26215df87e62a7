"""Run directories written by a test, as `muster up` leaves them (pids.json, logs/,
events.jsonl), for the commands that read them without any real run."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path


def dead_pid() -> int:
    """The pid of a process that has exited (and was reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def proc(name: str, role: str, pid: int, argv: list[str], run: Path,
         started: float | None = None) -> dict:
    return {"name": name, "role": role, "pid": pid, "pgid": pid, "argv": argv,
            "log": str(run / "logs" / f"{name}.log"),
            "started": time.time() if started is None else started}


def write_run(run: Path, *, launcher_pid: int, started: float | None = None,
              router: str = "tcp/127.0.0.1:9", processes: list[dict] = (),
              events: list[dict] = ()) -> Path:
    (run / "logs").mkdir(parents=True, exist_ok=True)
    table = {"mission": "smoke", "router": router, "launcher_pid": launcher_pid,
             "started": time.time() if started is None else started,
             "processes": list(processes)}
    (run / "pids.json").write_text(json.dumps(table), encoding="utf-8")
    if events:
        (run / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events),
                                          encoding="utf-8")
    return run

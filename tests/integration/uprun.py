"""Helpers for the `muster up` integration tests: start a run, watch it, read what it left.

Every process is started through the `procs` fixture (own process group, tagged environment),
so whatever a test leaves running is found and reported; on top of that each test checks, from
the run's own pids.json, that every process the run recorded is gone.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from agent.journal import read_journal, replay
from missions.loader import load_mission
from missions.model import Mission
from monitor.events import read_events
from muster.children import alive
from muster.rundir import RunDir
from protocol.messages import Envelope, TaskEvent, WorldState
from protocol.zenoh_bus import ZenohBus
from tests.helpers.procs import REPO, Child, ProcessGroup, StillRunning

MISSIONS = Path(__file__).parent / "missions"
UP_EXTRA: list[str] = []


@dataclass
class UpRun:
    rc: int
    run_dir: Path
    summary: dict
    table: dict
    events: list[dict]
    output: str

    def pids(self) -> list[int]:
        return [p["pid"] for p in self.table["processes"]]

    def processes(self, role: str) -> list[dict]:
        return [p for p in self.table["processes"] if p["role"] == role]


def start_up(procs: ProcessGroup, run_dir: Path, mission: str, *args: str,
             timeout: float = 60.0) -> Child:
    """`muster up MISSION --headless --run-dir DIR --timeout T ARGS...` as a child."""
    cmd = ["-m", "muster", "up", mission, "--headless", "--run-dir", str(run_dir),
           "--timeout", f"{timeout:g}", "--journal", *UP_EXTRA, *args]
    return procs.python(*cmd, name="muster up")


def finish(child: Child, run_dir: Path, timeout: float = 90.0) -> UpRun:
    """Wait for `muster up` to exit; read its summary, pids.json and event log."""
    try:
        rc = child.wait(timeout)
    except StillRunning as exc:
        child.terminate()
        child.wait(20)
        raise AssertionError(f"muster up did not finish in {timeout} s:\n{exc}\n"
                             f"{agents_views(run_dir)}") from None
    summary = json.loads((run_dir / "summary.json").read_text())
    table = json.loads((run_dir / "pids.json").read_text())
    events = read_events(run_dir / "events.jsonl") if (run_dir / "events.jsonl").exists() \
        else []
    output = child.output()
    if rc != 0:
        output += "\n" + agents_views(run_dir, summary.get("strategy", "dptss"))
    return UpRun(rc, run_dir, summary, table, events, output)


def agents_views(run_dir: Path, strategy: str = "dptss") -> str:
    """What each agent believed about the tasks left, rebuilt from its journal (start_up runs
    every agent with --journal): the part of a failed run's story no log holds."""
    try:
        return _agents_views(run_dir, strategy)
    except Exception as exc:  # a diagnosis must never hide the failure it is for
        return f"(no agents' views: {type(exc).__name__}: {exc})"


def _agents_views(run_dir: Path, strategy: str) -> str:
    mission = mission_of(run_dir)
    lines = ["--- each agent's last view of the tasks left (replayed from its journal) ---"]
    for robot in (r.id for r in mission.robots):
        path = RunDir(run_dir).journal(robot)
        if not path.exists():  # (an agent that never started: the others still tell)
            continue
        core, batches = None, 0
        for _wall, _batch, _actions, core in replay(mission, robot, strategy,
                                                     read_journal(path)):
            batches += 1
        if core is None:
            continue
        b, classes = core.b, core.cls.refresh()
        lines.append(f"{robot}: {batches} batches, sim {core.now:.2f}, free {core.free()}, "
                     f"alive {','.join(sorted(b.alive))}, selects {core.strategy.select(core.now)}")
        for tid, ts in b.tasks.items():
            if ts.achieved:
                continue
            c = b.live_coalition(tid)
            lines.append(f"  {tid}: {classes.get(tid)}; coalition "
                         f"{f'{c.leader} {c.state}' if c else '-'}; auctions "
                         f"{sorted(b.auctions.get(tid, {}))}; started {ts.started_at:.2f}; "
                         f"world robots {','.join(ts.world_robots) or '-'}")
    return "\n".join(lines)


def assert_all_gone(run: UpRun, extra: tuple[int, ...] = ()) -> None:
    """No process the run recorded (nor any pid in `extra`) is still running."""
    left = [p for p in (*run.pids(), *extra) if alive(p)]
    assert not left, f"processes left running: {left}"


def mission_of(run_dir: Path) -> Mission:
    return load_mission(run_dir / "mission.toml")


def muster(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run a short muster command (kill, revive) to completion."""
    return subprocess.run([sys.executable, "-m", "muster", *args], cwd=REPO, text=True,
                          capture_output=True, timeout=timeout)


class Observer:
    """A test's own view of a run, through its own client of the run's router."""

    def __init__(self, router: str, mission: str, base=None) -> None:
        # `base`: credentials for a secured run's router (muster.zenoh_access.base_config)
        self.bus = ZenohBus("observer", mission, router, base=base)
        self.events: list[TaskEvent] = []
        self.time = 0.0
        self.alive: set[str] = set()
        self.bus.subscribe(self.bus.keys.family_all("task"), self._task)
        self.bus.subscribe(self.bus.keys.world_state(), self._world, latest_only=True)
        self.bus.watch_liveliness(
            lambda node, up: self.alive.add(node) if up else self.alive.discard(node))

    def _task(self, key: str, env: Envelope) -> None:
        if isinstance(env.body, TaskEvent):
            self.events.append(env.body)

    def _world(self, key: str, env: Envelope) -> None:
        if isinstance(env.body, WorldState):
            self.time = env.body.time

    def achieved(self) -> set[str]:
        return {e.task for e in self.events if e.state == "achieved"}

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str,
             up: Child | None = None) -> None:
        """Poll until `predicate()`; fail after `timeout` s (or when `up` exited first)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if up is not None and up.popen.poll() is not None:
                raise AssertionError(f"muster up exited while waiting for {what}:\n"
                                     f"{up.output()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no {what} within {timeout} s")
            self.bus.poll(timeout=0.05)

    def close(self) -> None:
        self.bus.close()

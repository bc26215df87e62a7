"""`muster monitor`, `muster status` and `muster watch` against a real router, with scripted
nodes (tests/monitor/fake_node.py) playing one agent and the world.

One scenario, in phases: a fresh monitor rebuilds from the nodes' snapshots and logs what they
then publish; SIGTERM ends it cleanly; while no monitor runs, the world achieves more; a
restarted monitor (same run directory, a torn last line left by a crash) appends, recovers
what it missed from the snapshots within 2 s, and re-logs nothing old. status and watch attach
to the same run.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from missions.loader import load_mission
from monitor.events import read_events
from monitor.invariants import check
from tests.helpers.procs import Child, ProcessGroup

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(180)]

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "missions/smoke.toml"
PREFIX = "muster/v1/smoke"


class Node:
    """A fake_node child and its command channel."""

    def __init__(self, procs: ProcessGroup, node: str, role: str, router: str):
        self.n = 0
        self.child: Child = procs.python("-m", "tests.monitor.fake_node", node, "smoke", router,
                                         role, ready=rf"^CHILD_READY {node}", timeout=30,
                                         stdin=subprocess.PIPE, name=f"fake {node}")

    def send(self, cmd: dict, timeout: float = 15.0) -> None:
        self.n += 1
        self.child.popen.stdin.write(json.dumps(cmd) + "\n")
        self.child.popen.stdin.flush()
        self.child.wait_for(rf"^OK {self.n}$", timeout)

    def get(self, what: str) -> list[dict]:
        self.send({"get": what})
        line = [x for x in self.child.stdout_lines if x.startswith("GOT ")][-1]
        return json.loads(line[4:])

    def publish(self, type_name: str, body: dict, sim_time: float) -> None:
        self.send({"publish": type_name, "body": body, "sim_time": sim_time})


def status(robot: str, task: str = "", state: str = "idle") -> dict:
    return {"robot": robot, "x": 2.5, "y": 2.5, "theta": 0.0, "battery": 900.0, "state": state,
            "task": task, "role": 0 if task else -1, "strategy": "dptss"}


def world_snapshot(t: float, achieved: dict[str, float]) -> dict:
    tasks = [{"task": tid, "state": "achieved" if tid in achieved else "pending",
              "end": achieved.get(tid, -1.0)} for tid in ("push-box", "carry-can", "look", "meet")]
    return {"node": "world", "role": "world", "time": t, "tasks": tasks}


def agent_snapshot(t: float, task: str, aid: str, members: list[str], start: float) -> dict:
    return {"node": "r1", "role": "agent", "time": t, "alive": ["r1", "world"],
            "status": [status("r1", task, "executing")],
            "tasks": [{"task": task, "state": "executing", "auction_id": aid, "start": start,
                       "coalition": [{"robot": r, "role": i, "cost": 1.0}
                                     for i, r in enumerate(members)]}]}


def start_monitor(procs: ProcessGroup, router: str, run_dir: Path) -> tuple[Child, float]:
    t0 = time.monotonic()
    child = procs.python("-m", "muster", "monitor", "--mission", str(SMOKE), "--connect", router,
                         "--run-dir", str(run_dir), ready=r"^MONITOR_READY smoke ", timeout=30,
                         name="monitor")
    return child, time.monotonic() - t0


def wait_log(path: Path, predicate, timeout: float = 15.0) -> list[dict]:
    """The log once `predicate(events)` holds (the monitor writes it from another process)."""
    deadline = time.monotonic() + timeout
    while True:
        events = read_events(path)
        if predicate(events):
            return events
        assert time.monotonic() < deadline, [e["kind"] for e in events]
        time.sleep(0.05)


def served_states(node: Node, predicate, timeout: float = 10.0) -> dict[str, str]:
    """Task states in the monitor's served snapshot once `predicate` holds (it is refreshed
    every runtime.SNAPSHOT_EVERY)."""
    deadline = time.monotonic() + timeout
    while True:
        served = node.get("snapshot/monitor")
        assert len(served) == 1 and served[0]["node"] == "monitor", served
        states = {tb["task"]: tb["state"] for tb in served[0]["tasks"]}
        if predicate(states) or time.monotonic() > deadline:
            return states


def kinds(events: list[dict], kind: str, **match) -> list[dict]:
    return [e for e in events if e["kind"] == kind and all(e.get(k) == v
                                                           for k, v in match.items())]


def test_monitor_logs_restarts_and_serves_status_and_watch(procs, router, tmp_path):
    run = tmp_path / "run"
    log = run / "events.jsonl"
    world = Node(procs, "world", "world", router)
    r1 = Node(procs, "r1", "agent", router)
    world.send({"snapshot": world_snapshot(5.0, {"push-box": 5.0})})
    r1.send({"snapshot": agent_snapshot(5.0, "carry-can", "carry-can.r1.1", ["r1"], 1.0)})

    # -- phase 1: a fresh monitor rebuilds from the snapshots, then logs live traffic
    mon, _ = start_monitor(procs, router, run)
    events = read_events(log)
    assert events[0]["kind"] == "run_start" and events[0]["robots"] == ["r1", "r2", "r3"]
    assert all(isinstance(e.get("wall"), float) for e in events)
    assert kinds(events, "task_achieved", task="push-box", recovered=True)[0]["t"] == 5.0
    assert kinds(events, "task_started", task="carry-can", recovered=True)
    assert (run / "mission.toml").exists()

    r1.send({"wait_subscriber": "award", "key": f"{PREFIX}/award/look/r1"})
    r1.publish("award", {"task": "look", "auction_id": "look.r1.2",
                         "members": [{"robot": "r1", "role": 0, "cost": 2.0}]}, 6.0)
    world.send({"wait_subscriber": "task_event", "key": f"{PREFIX}/task/look"})
    world.publish("task_event", {"task": "look", "state": "started", "progress": 0.1,
                                 "robots": ["r1"]}, 7.0)
    world.publish("task_event", {"task": "look", "state": "achieved", "progress": 1.0,
                                 "robots": ["r1"]}, 9.0)
    events = wait_log(log, lambda ev: kinds(ev, "task_achieved", task="look"))
    assert len(kinds(events, "robot_alive", robot="r1")) == 1
    assert kinds(events, "award", task="look", auction_id="look.r1.2", members=["r1"])
    assert kinds(events, "task_started", task="look", auction_id="look.r1.2")
    served = served_states(r1, lambda st: st.get("look") == "achieved")
    assert served == {"push-box": "achieved", "look": "achieved", "carry-can": "executing",
                      "meet": "waiting"}
    assert r1.get("mission")[0]["mission"] == "smoke"

    # -- phase 2: SIGTERM ends it cleanly, with the final counts
    mon.terminate()
    assert mon.wait(15) == 0, mon.output()
    events = read_events(log)
    assert events[-1]["kind"] == "run_end" and events[-1]["achieved"] is False
    assert kinds(events, "messages")[-1]["counts"]["task_event"] == 2

    # -- phase 3: meanwhile the world achieves carry-can; r1 moves on to meet with r2
    world.send({"snapshot": world_snapshot(14.0, {"push-box": 5.0, "look": 9.0,
                                                  "carry-can": 12.0})})
    r1.send({"snapshot": agent_snapshot(14.0, "meet", "meet.r1.3", ["r1", "r2"], 13.0)})
    with open(log, "a", encoding="utf-8") as fh:
        fh.write('{"kind": "pose", "robot": "r1", "t": 1')  # a crash mid-write
    before = len(read_events(log))
    mon, took = start_monitor(procs, router, run)
    events = read_events(log)
    new = events[before:]
    assert new[0]["kind"] == "monitor_restart" and new[0]["resumed"] == before
    recovered = [e for e in new if e.get("recovered")]
    rebuild = recovered[-1]["wall"] - new[0]["wall"]
    print(f"restarted monitor: ready {took:.2f} s after spawn, rebuilt in {rebuild:.3f} s")
    assert rebuild < 2.0, (took, recovered)
    achieved = Counter(e["task"] for e in kinds(events, "task_achieved"))
    assert achieved == {"push-box": 1, "look": 1, "carry-can": 1}
    assert kinds(new, "task_achieved", task="carry-can")[0]["t"] == 12.0
    assert kinds(new, "award", task="meet", auction_id="meet.r1.3", recovered=True)
    assert kinds(new, "task_started", task="meet", recovered=True)[0]["t"] == 13.0
    assert not kinds(events, "run_start")[1:]

    # -- status and watch attach to the same run
    out = subprocess.run([sys.executable, "-m", "muster", "status", "--connect", router,
                          "--mission", "smoke", "--json", "--listen", "0.3"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    picture = json.loads(out.stdout)
    states = {t["id"]: t["state"] for t in picture["tasks"]}
    assert states == {"push-box": "achieved", "carry-can": "achieved", "look": "achieved",
                      "meet": "executing"}
    assert picture["achieved"] == 3 and picture["total"] == 4
    robots = {r["id"]: r for r in picture["robots"]}
    assert robots["r1"]["alive"] is True and robots["r1"]["task"] == "meet"
    out = subprocess.run([sys.executable, "-m", "muster", "watch", "--connect", router,
                          "--mission", "smoke", "--duration", "1", "--refresh", "5"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60,
                         env={**_env(), "COLUMNS": "150"})
    assert out.returncode == 0, out.stderr
    assert "muster · smoke" in out.stdout and "3/4 tasks" in out.stdout
    assert "meet" in out.stdout and "executing" in out.stdout

    mon.terminate()
    assert mon.wait(15) == 0, mon.output()
    final = read_events(log)
    assert [v for v in check(final, load_mission(SMOKE)) if v.invariant.startswith("achieved")] \
        == []


def _env() -> dict[str, str]:
    import os
    return {k: v for k, v in os.environ.items() if k != "COLUMNS"}


def test_status_finds_the_latest_run_from_pids_json(procs, router, tmp_path):
    """No --connect/--mission: the run directory's pids.json names router and mission."""
    run = tmp_path / "runs" / "smoke-1"
    run.mkdir(parents=True)
    (run / "pids.json").write_text(json.dumps({
        "mission": "smoke", "router": router, "launcher_pid": 1, "started": time.time(),
        "processes": []}))
    (run / "mission.toml").write_text(SMOKE.read_text())
    world = Node(procs, "world", "world", router)
    world.send({"snapshot": world_snapshot(3.0, {"carry-can": 2.5})})
    out = subprocess.run([sys.executable, "-m", "muster", "status", "--run-dir", str(run),
                          "--json", "--listen", "0"], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    states = {t["id"]: t["state"] for t in json.loads(out.stdout)["tasks"]}
    assert states == {"push-box": "active", "carry-can": "achieved", "look": "waiting",
                      "meet": "waiting"}
    out = subprocess.run([sys.executable, "-m", "muster", "status", "--run-dir",
                          str(tmp_path / "nothing")], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and "pids.json" in out.stderr

"""`muster world` as a process over Zenoh: readiness, commands, events, snapshot, frames, exit."""

from __future__ import annotations

import queue
import time

import pytest

from protocol.messages import Command, Snapshot, TaskEvent, WorldState
from protocol.zenoh_bus import ZenohBus

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(120)]


def wait_until(bus: ZenohBus, predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        bus.poll(timeout=0.1)
        if predicate():
            return True
    return False


def test_world_process_runs_a_task_over_zenoh(procs, router, tmp_path):
    frames = tmp_path / "frames"
    world = procs.python("-m", "muster", "world", "missions/smoke.toml", "--connect", router,
                         "--speed", "10", "--seed", "3", "--snapshot-every", "5",
                         "--out", str(frames), ready=r"^WORLD_READY smoke 3", timeout=30,
                         name="world")
    events: queue.SimpleQueue[TaskEvent] = queue.SimpleQueue()
    latest: list[WorldState] = []
    alive: set[str] = set()
    with ZenohBus("r1", "smoke", router) as bus:
        bus.subscribe(bus.keys.family_all("task"), lambda k, e: events.put(e.body))
        bus.subscribe(bus.keys.world_state(), lambda k, e: latest.append(e.body),
                      latest_only=True)
        bus.watch_liveliness(lambda node, up: alive.add(node) if up else alive.discard(node))
        assert wait_until(bus, lambda: "world" in alive and latest, 10.0)
        assert latest[-1].speed == 10.0 and {r.id for r in latest[-1].robots} == {"r1", "r2", "r3"}
        bus.publish(Command(robot="r1", kind="push", task="push-box", target="box1", x=9.0, y=9.0))
        seen: list[TaskEvent] = []

        def achieved() -> bool:
            while not events.empty():
                seen.append(events.get())
            return any(e.task == "push-box" and e.state == "achieved" for e in seen)

        assert wait_until(bus, achieved, 30.0), [(e.task, e.state) for e in seen]
        assert seen[0].state == "started" and seen[0].robots == ("r1",)

        def box_in_goal() -> bool:
            box = next(o for o in latest[-1].objects if o.id == "box1")
            return 8.0 <= box.x <= 10.0 and 8.0 <= box.y <= 10.0

        assert wait_until(bus, box_in_goal, 5.0)  # telemetry agrees with the event
        t_sim = latest[-1].time
        replies = bus.get(bus.keys.snapshot("world"), timeout=2.0)
        assert len(replies) == 1 and isinstance(replies[0].body, Snapshot)
        beliefs = {b.task: b for b in replies[0].body.tasks}
        assert beliefs["push-box"].state == "achieved" and beliefs["look"].state == "pending"
        assert replies[0].body.time >= t_sim - 1.0
    world.terminate()
    assert world.wait(15) == 0, world.output()
    assert "WORLD_DONE" in world.output()
    pngs = sorted(frames.glob("frame-*.png"))
    assert pngs and pngs[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

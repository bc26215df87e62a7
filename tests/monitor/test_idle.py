"""Why a robot is idle, from the monitor's picture."""

from __future__ import annotations

from monitor.events import EventLog
from monitor.idle import idle_reason
from monitor.state import MissionState
from protocol.messages import Status
from tests.monitor.statekit import Wire, award, join, smoke, task_event

W0 = 1000.0


def status(robot: str, state: str, task: str = "") -> Status:
    return Status(robot=robot, x=1.0, y=1.0, theta=0.0, battery=100.0, state=state, task=task,
                  role=0 if task else -1)


def picture() -> tuple[MissionState, Wire]:
    s, w = MissionState(smoke(), log=EventLog()), Wire()
    for node in ("r1", "r2", "r3", "world"):
        s.on_liveliness(node, True, W0)
    return s, w


def why(s: MissionState, robot: str) -> str:
    return idle_reason(s, robot, s.task_states())


def test_open_tasks_it_can_do_dead_recharging_and_nothing_left():
    s, w = picture()
    s.on_message(w.env("r1", status("r1", "idle")), W0)
    assert why(s, "r1").startswith("deciding: 2 open task(s) it can do (push-box, carry-can")
    s.on_message(w.env("r2", status("r2", "charging")), W0)
    assert why(s, "r2") == "recharging"
    s.on_liveliness("r2", False, W0 + 1)
    s.tick(W0 + 2)
    assert why(s, "r2") == "dead"
    s.on_message(w.env("r3", status("r3", "travelling", "look")), W0 + 2)
    assert why(s, "r3") == ""
    for tid in ("push-box", "carry-can", "look"):
        s.on_message(w.env("world", task_event(tid, "achieved", "r1", progress=1.0)), W0 + 3)
    s.on_message(w.env("r3", status("r3", "idle")), W0 + 3)
    assert why(s, "r3") == "deciding: 1 open task(s) it can do (meet)"  # any robot
    s.on_message(w.env("world", task_event("meet", "achieved", "r1", progress=1.0)), W0 + 4)
    assert why(s, "r3") == "nothing left it can do"


def test_waiting_in_a_coalition_and_on_dependencies():
    s, w = picture()
    s.on_message(w.env("r1", award("meet", "m1", "r1", "r2")), W0)
    s.on_message(w.env("r1", join("meet", "m1", ready=True)), W0)
    s.on_message(w.env("r1", status("r1", "forming", "meet")), W0)
    assert why(s, "r1") == "meet: waiting for r2 to be in place"
    s.on_message(w.env("r3", status("r3", "idle")), W0)
    # r3 (push, camera) can do push-box (open) and look (waits on push-box)
    assert why(s, "r3").startswith("deciding: 1 open task(s) it can do (push-box)")
    s.on_message(w.env("r2", award("push-box", "p1", "r2")), W0)
    assert why(s, "r3") == "the tasks it can do are taken; the rest wait on push-box"

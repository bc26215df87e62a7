"""Inspection points and dwell presence."""

from __future__ import annotations

from missions.model import Task
from protocol.messages import Command, Fault
from tests.world.builders import CAMERA, GRIPPER, PUSHER, mission, role
from world import WorldSim

POINTS = ((5.0, 3.0), (9.0, 3.0), (9.0, 8.0))


def inspect_sim(duration: float = 0.5) -> WorldSim:
    m = mission([("cam", CAMERA, (2.0, 2.0)), ("push", PUSHER, (2.0, 4.0))],
                tasks=[Task("i1", "inspect", (role("camera"),), points=POINTS, duration=duration)])
    return WorldSim(m)


def visit(sim: WorldSim, rid: str, p, stay: float) -> None:
    sim.apply(Command(robot=rid, kind="inspect", task="i1", x=p[0], y=p[1]))
    assert sim.run_until(lambda s: s.bodies.robots[rid].arrived, 20.0)
    sim.advance(stay)


def test_inspection_completes_when_a_capable_robot_has_seen_every_point():
    sim = inspect_sim()
    remaining = []
    for p in POINTS:
        assert not sim.tasks.achieved("i1")
        visit(sim, "cam", p, 0.7)
        remaining += [e.remaining for e in sim.drain_task_events()]
    assert sim.tasks.achieved("i1")
    # Points left, counted down: started at the first point, then one event per point seen.
    assert remaining == sorted(remaining, reverse=True)
    assert set(remaining) == {3.0, 2.0, 1.0, 0.0}


def test_a_robot_without_the_capability_sees_nothing():
    sim = inspect_sim()
    for p in POINTS:
        visit(sim, "push", p, 1.0)
    assert not sim.tasks.achieved("i1")
    assert sim.drain_task_events() == []


def test_passing_by_is_not_inspecting_when_points_need_time():
    sim = inspect_sim(duration=2.0)
    visit(sim, "cam", POINTS[0], 0.5)
    assert sim.tasks.trackers["i1"].seen == [False, False, False]
    sim.advance(2.0)
    assert sim.tasks.trackers["i1"].seen == [True, False, False]


def test_degraded_camera_no_longer_counts():
    sim = inspect_sim()
    assert sim.inject(Fault(kind="degrade", target="cam", capability="camera", value=0.0))
    for p in POINTS:
        visit(sim, "cam", p, 1.0)
    assert not sim.tasks.achieved("i1")


def dwell_sim(zero_travel: bool = False, scale: float = 1.0) -> WorldSim:
    fleet = [("a", PUSHER, (2.0, 2.0)), ("b", PUSHER, (2.0, 3.0)), ("g", GRIPPER, (2.0, 4.0))]
    m = mission(fleet, zero_travel=zero_travel,
                tasks=[Task("d1", "dwell", (role("push", count=2),), location=(10.0, 6.0),
                            duration=3.0)])
    return WorldSim(m, duration_scale={"d1": scale})


def dwell(sim: WorldSim, rid: str) -> None:
    assert sim.apply(Command(robot=rid, kind="dwell", task="d1", x=10.0, y=6.0, duration=3.0))


def test_dwell_needs_all_roles_present_for_the_duration():
    sim = dwell_sim()
    dwell(sim, "a")
    dwell(sim, "g")  # wrong capability: fills no role
    sim.advance(15.0)
    assert sim.drain_task_events() == []  # one pusher present is not enough
    dwell(sim, "b")
    assert sim.run_until(lambda s: s.tasks.entries["d1"].state == "active", 20.0)
    t0 = sim.time
    assert sim.run_until(lambda s: s.tasks.achieved("d1"), 10.0)
    assert 2.9 <= sim.time - t0 <= 3.3
    events = sim.drain_task_events()
    assert events[0].state == "started" and events[-1].state == "achieved"
    assert set(events[-1].robots) == {"a", "b", "g"}


def test_dwell_is_interrupted_when_presence_is_lost_and_time_does_not_run():
    sim = dwell_sim()
    dwell(sim, "a")
    dwell(sim, "b")
    assert sim.run_until(lambda s: s.tasks.entries["d1"].state == "active", 20.0)
    sim.advance(1.0)
    sim.apply(Command(robot="b", kind="goto", x=2.0, y=10.0))
    assert sim.run_until(lambda s: s.tasks.entries["d1"].state == "interrupted", 5.0)
    served = sim.tasks.trackers["d1"].served
    assert 0.9 <= served < 2.0
    sim.advance(3.0)
    assert sim.tasks.trackers["d1"].served == served
    dwell(sim, "b")
    assert sim.run_until(lambda s: s.tasks.achieved("d1"), 20.0)
    states = [e.state for e in sim.drain_task_events()]
    assert states[0] == "started" and "interrupted" in states and states[-1] == "achieved"


def test_zero_travel_presence_is_immediate_and_duration_is_scaled():
    sim = dwell_sim(zero_travel=True, scale=0.5)
    dwell(sim, "a")
    dwell(sim, "b")
    assert sim.run_until(lambda s: s.tasks.achieved("d1"), 5.0)
    assert 1.4 <= sim.time <= 1.8  # 3 s * 0.5, nobody moved
    xs = [r.x for r in sim.state().robots]
    assert xs == [2.0, 2.0, 2.0]


def test_stopped_body_does_not_count_as_present():
    sim = dwell_sim(zero_travel=True)
    dwell(sim, "a")
    dwell(sim, "b")
    assert sim.inject(Fault(kind="stop_body", target="b"))
    sim.advance(5.0)
    assert not sim.tasks.achieved("d1")
    assert sim.inject(Fault(kind="resume_body", target="b"))
    assert sim.run_until(lambda s: s.tasks.achieved("d1"), 5.0)

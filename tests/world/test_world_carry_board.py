"""Items ride in a gripper; robots ride on a carrier."""

from __future__ import annotations

import math

from missions.model import Item, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import CAMERA, CARRIER, GRIPPER, PUSHER, mission, role
from world import WorldSim


def carry_sim() -> WorldSim:
    m = mission([("g1", GRIPPER, (4.0, 6.0)), ("p1", PUSHER, (4.0, 8.0))],
                items=[Item("it", (6.0, 6.0))], zones=[Zone("dock", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("c1", "carry", (role("gripper"),), object="it", target="dock")])
    return WorldSim(m, seed=3)


def obj(sim: WorldSim, oid: str):
    return next(o for o in sim.state().objects if o.id == oid)


def robot(sim: WorldSim, rid: str):
    return next(r for r in sim.state().robots if r.id == rid)


def goto(sim: WorldSim, rid: str, x: float, y: float, task: str = "", timeout: float = 30.0):
    assert sim.apply(Command(robot=rid, kind="goto", task=task, x=x, y=y))
    assert sim.run_until(lambda s: s.bodies.robots[rid].arrived, timeout), sim.state()


def test_grip_out_of_reach_is_refused():
    sim = carry_sim()
    assert not sim.apply(Command(robot="g1", kind="grip", task="c1", target="it"))
    assert "out of reach" in sim.last_refusal["g1"]
    assert sim.rejected["grip"] == 1


def test_robot_without_gripper_cannot_grip():
    sim = carry_sim()
    goto(sim, "p1", 6.0, 6.0)
    assert not sim.apply(Command(robot="p1", kind="grip", target="it"))
    assert sim.last_refusal["p1"] == "grip: no gripper"


def test_carried_item_moves_with_its_carrier_and_lands_in_the_zone():
    sim = carry_sim()
    goto(sim, "g1", 6.0, 6.0, task="c1")
    assert sim.apply(Command(robot="g1", kind="grip", task="c1", target="it"))
    assert obj(sim, "it").held_by == "g1" and robot(sim, "g1").carrying == "it"
    assert [e.state for e in sim.drain_task_events()] == []  # task physics runs on the next tick
    sim.advance(0.2)
    assert [e.state for e in sim.drain_task_events()] == ["started"]
    sim.apply(Command(robot="g1", kind="goto", task="c1", x=15.0, y=6.0))
    for _ in range(20):  # en route, the item stays in the gripper
        sim.advance(0.25)
        r, it = robot(sim, "g1"), obj(sim, "it")
        assert math.hypot(r.x - it.x, r.y - it.y) < 0.05
    assert sim.run_until(lambda s: s.bodies.robots["g1"].arrived, 30.0)
    assert not sim.tasks.achieved("c1")  # still held: not delivered yet
    assert sim.apply(Command(robot="g1", kind="release", task="c1"))
    sim.advance(0.5)
    it = obj(sim, "it")
    assert it.held_by == "" and 14.0 <= it.x <= 16.0 and 5.0 <= it.y <= 7.0
    assert sim.tasks.achieved("c1")
    events = sim.drain_task_events()
    assert [e.state for e in events].count("achieved") == 1
    assert events[-1].state == "achieved" and events[-1].robots == ("g1",)
    sim.advance(2.0)
    assert sim.drain_task_events() == []


def test_release_outside_the_zone_is_not_a_delivery():
    sim = carry_sim()
    goto(sim, "g1", 6.0, 6.0, task="c1")
    sim.apply(Command(robot="g1", kind="grip", task="c1", target="it"))
    goto(sim, "g1", 10.0, 6.0, task="c1")
    sim.apply(Command(robot="g1", kind="release", task="c1"))
    sim.advance(1.0)
    assert not sim.tasks.achieved("c1")
    it = obj(sim, "it")
    assert abs(it.x - 10.0) < 0.15 and it.held_by == ""


def board_sim(target: str = "far") -> WorldSim:
    m = mission([("car", CARRIER, (4.0, 6.0)), ("cam", CAMERA, (4.0, 6.8))],
                zones=[Zone("far", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("b1", "board", (role("carrier"), role("camera")), target=target)])
    return WorldSim(m, seed=5)


def test_boarded_robot_moves_with_its_carrier_and_the_ride_completes_the_task():
    sim = board_sim()
    assert sim.apply(Command(robot="cam", kind="board", task="b1", target="car"))
    assert robot(sim, "cam").carrier == "car"
    # A passenger cannot drive itself.
    assert not sim.apply(Command(robot="cam", kind="goto", task="b1", x=1.0, y=1.0))
    sim.apply(Command(robot="car", kind="goto", task="b1", x=15.0, y=6.0))
    start = robot(sim, "cam")
    for _ in range(12):
        sim.advance(0.5)
        c, p = robot(sim, "car"), robot(sim, "cam")
        assert math.hypot(c.x - p.x, c.y - p.y) < 0.05
    assert robot(sim, "cam").x - start.x > 3.0
    assert sim.run_until(lambda s: s.tasks.achieved("b1"), 30.0)
    assert sim.bodies.robots["cam"].battery == sim.bodies.robots["cam"].type.battery.capacity
    assert sim.apply(Command(robot="cam", kind="alight"))
    c, p = robot(sim, "car"), robot(sim, "cam")
    assert p.carrier == "" and math.hypot(c.x - p.x, c.y - p.y) > 0.6
    sim.apply(Command(robot="cam", kind="goto", x=15.0, y=9.0))
    assert sim.run_until(lambda s: s.bodies.robots["cam"].arrived, 20.0)
    states = [e.state for e in sim.drain_task_events()]
    assert states.count("achieved") == 1


def test_board_needs_an_adjacent_carrier():
    m = mission([("car", CARRIER, (4.0, 6.0)), ("cam", CAMERA, (8.0, 6.0))])
    sim = WorldSim(m)
    assert not sim.apply(Command(robot="cam", kind="board", target="car"))
    assert "not adjacent" in sim.last_refusal["cam"]
    assert not sim.apply(Command(robot="cam", kind="board", target="cam"))

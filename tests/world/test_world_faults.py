"""Fault injection: stop a body, degrade an ability, displace an object, drain a battery."""

from __future__ import annotations

import math

from missions.model import Box, Item, Rect, Task, Zone
from protocol.messages import Command, Fault
from tests.world.builders import GRIPPER, PUSHER, mission, role
from world import WorldSim
from world.space import G


def robot(sim: WorldSim, rid: str):
    return next(r for r in sim.state().robots if r.id == rid)


def obj(sim: WorldSim, oid: str):
    return next(o for o in sim.state().objects if o.id == oid)


def test_stopped_body_halts_and_resumes_its_command():
    sim = WorldSim(mission([("r1", PUSHER, (2.0, 6.0))]))
    sim.apply(Command(robot="r1", kind="goto", x=15.0, y=6.0))
    sim.advance(2.0)
    assert sim.inject(Fault(kind="stop_body", target="r1"))
    sim.advance(1.0)  # brakes within a fraction of a second
    x = robot(sim, "r1").x
    sim.advance(3.0)
    r = robot(sim, "r1")
    assert r.stopped and abs(r.x - x) < 0.01
    assert sim.inject(Fault(kind="resume_body", target="r1"))
    assert sim.run_until(lambda s: s.bodies.robots["r1"].arrived, 20.0)
    assert not robot(sim, "r1").stopped


def test_degraded_force_makes_a_movable_box_immovable():
    mass = 0.8 * PUSHER.force / (G * 0.5)  # one full-strength pusher suffices
    m = mission([("r1", PUSHER, (4.0, 6.0))], boxes=[Box("b", (6.0, 6.0), mass=mass)],
                zones=[Zone("z", Rect(12.0, 5.0, 14.0, 7.0))],
                tasks=[Task("p", "push", (role("push"),), object="b", target="z")])
    sim = WorldSim(m)
    assert sim.inject(Fault(kind="degrade", target="r1", capability="force", value=0.5))
    sim.apply(Command(robot="r1", kind="push", task="p", target="b", x=13.0, y=6.0))
    sim.advance(10.0)
    assert abs(obj(sim, "b").x - 6.0) < 0.3
    blocked = [e for e in sim.drain_task_events() if e.state == "blocked"]
    assert blocked and blocked[0].reqno == 2  # 0.8 F of friction over 0.5 F pushers
    sim.inject(Fault(kind="degrade", target="r1", capability="force", value=1.0))
    assert sim.run_until(lambda s: s.tasks.achieved("p"), 30.0)


def test_displace_moves_an_object_and_a_held_item_falls_out():
    m = mission([("g1", GRIPPER, (5.0, 5.0))], items=[Item("it", (5.0, 5.0))],
                boxes=[Box("b", (9.0, 9.0))])
    sim = WorldSim(m)
    assert sim.inject(Fault(kind="displace", target="b", x=3.0, y=3.0))
    b = obj(sim, "b")
    assert (b.x, b.y) == (3.0, 3.0)
    assert sim.apply(Command(robot="g1", kind="grip", target="it"))
    assert sim.inject(Fault(kind="displace", target="it", x=12.0, y=2.0))
    sim.advance(0.5)
    it = obj(sim, "it")
    assert it.held_by == "" and math.hypot(it.x - 12.0, it.y - 2.0) < 1e-6
    assert robot(sim, "g1").carrying == ""


def test_displaced_robot_drives_back_to_its_goal():
    sim = WorldSim(mission([("r1", PUSHER, (2.0, 6.0))]))
    sim.apply(Command(robot="r1", kind="goto", x=6.0, y=6.0))
    assert sim.run_until(lambda s: s.bodies.robots["r1"].arrived, 20.0)
    odo = sim.bodies.robots["r1"].odometer
    sim.inject(Fault(kind="displace", target="r1", x=12.0, y=9.0))
    assert sim.bodies.robots["r1"].odometer == odo  # a tow is not driving
    assert sim.run_until(lambda s: s.bodies.robots["r1"].arrived, 20.0)
    r = robot(sim, "r1")
    assert math.hypot(r.x - 6.0, r.y - 6.0) < 0.15


def test_drain_and_unknown_targets():
    sim = WorldSim(mission([("r1", PUSHER, (2.0, 6.0))]))
    assert sim.inject(Fault(kind="drain", target="r1", value=400.0))
    assert robot(sim, "r1").battery == PUSHER.battery.capacity - 400.0
    assert not sim.inject(Fault(kind="drain", target="ghost", value=1.0))
    assert not sim.inject(Fault(kind="displace", target="ghost"))
    assert not sim.inject(Fault(kind="degrade", target="r1"))
    assert sim.rejected["drain"] == 1

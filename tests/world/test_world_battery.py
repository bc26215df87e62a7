"""Batteries drain with distance and work, refill at chargers; an empty robot stops."""

from __future__ import annotations

import math

from missions.model import Box, Charger, Item, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import GRIPPER, PUSHER, mission, role, with_battery
from world import WorldSim


def robot(sim: WorldSim, rid: str):
    return next(r for r in sim.state().robots if r.id == rid)


def test_battery_drains_with_distance_driven():
    rt = with_battery(PUSHER, capacity=100.0, move=2.0, work=0.0, idle=0.0)
    sim = WorldSim(mission([("r1", rt, (2.0, 6.0))]))
    sim.advance(2.0)
    assert robot(sim, "r1").battery == 100.0  # idle rate 0: standing still is free
    sim.apply(Command(robot="r1", kind="goto", x=10.0, y=6.0))
    assert sim.run_until(lambda s: s.bodies.robots["r1"].arrived, 20.0)
    driven = sim.bodies.robots["r1"].odometer
    assert 7.8 < driven < 8.5
    assert math.isclose(robot(sim, "r1").battery, 100.0 - 2.0 * driven, rel_tol=1e-9)


def test_work_and_idle_drain_per_second():
    rt = with_battery(GRIPPER, capacity=100.0, move=0.0, work=2.0, idle=0.5)
    m = mission([("g1", rt, (5.0, 5.0))], items=[Item("it", (5.0, 5.0))])
    sim = WorldSim(m)
    sim.advance(2.0)
    assert math.isclose(robot(sim, "g1").battery, 99.0, abs_tol=0.05)  # 2 s idle
    assert sim.apply(Command(robot="g1", kind="grip", target="it"))
    sim.advance(2.0)
    assert math.isclose(robot(sim, "g1").battery, 95.0, abs_tol=0.1)  # 2 s carrying


def test_empty_robot_stops_and_recharges_at_a_charger():
    rt = with_battery(PUSHER, capacity=3.0, move=1.0, work=0.0, idle=0.0, charge=2.0)
    m = mission([("r1", rt, (2.0, 6.0))], chargers=[Charger("c1", (2.0, 6.0))],
                tasks=[Task("rc", "recharge", (role(),), target="c1")])
    sim = WorldSim(m)
    sim.apply(Command(robot="r1", kind="goto", x=12.0, y=6.0))
    sim.advance(8.0)
    r = robot(sim, "r1")
    assert r.battery == 0.0 and r.stopped
    assert 4.5 < r.x < 5.5  # ran dry after about 3 m
    sim.advance(5.0)
    assert abs(robot(sim, "r1").x - r.x) < 0.01  # an empty robot does not move
    # It cannot reach the charger by itself: move it there (a tow), then dock.
    from protocol.messages import Fault
    assert sim.inject(Fault(kind="displace", target="r1", x=2.1, y=6.0))
    assert sim.apply(Command(robot="r1", kind="dock", task="rc", target="c1"))
    assert sim.run_until(lambda s: s.tasks.achieved("rc"), 10.0)
    r = robot(sim, "r1")
    assert r.battery == 3.0 and not r.stopped
    states = [e.state for e in sim.drain_task_events()]
    assert states[0] == "started" and states[-1] == "achieved" and states.count("achieved") == 1
    sim.apply(Command(robot="r1", kind="goto", x=4.0, y=6.0))
    assert sim.run_until(lambda s: s.bodies.robots["r1"].arrived, 10.0)


def test_dock_drives_to_the_charger_and_charges_at_its_rate():
    rt = with_battery(PUSHER, capacity=50.0, move=1.0, idle=0.0, charge=1.0)
    m = mission([("r1", rt, (2.0, 6.0))], chargers=[Charger("c1", (8.0, 6.0), rate=10.0)])
    sim = WorldSim(m)
    sim.apply(Command(robot="r1", kind="dock", target="c1"))
    assert sim.run_until(lambda s: s.bodies.robots["r1"].docked == "c1", 20.0)
    low = robot(sim, "r1").battery
    assert low < 46.0  # 5.6 m driven, then at most one battery period of charging
    sim.advance(1.0)
    assert math.isclose(robot(sim, "r1").battery, min(50.0, low + 10.0), abs_tol=0.5)
    sim.apply(Command(robot="r1", kind="undock"))
    assert sim.bodies.robots["r1"].docked == ""


def test_pushing_costs_work():
    rt = with_battery(PUSHER, capacity=100.0, move=0.0, work=1.0, idle=0.0)
    m = mission([("r1", rt, (5.0, 6.0))], boxes=[Box("b", (6.0, 6.0), mass=100.0)],
                zones=[Zone("z", Rect(10, 5, 12, 7))],
                tasks=[Task("p", "push", (role("push", count=3),), object="b", target="z")])
    sim = WorldSim(m)
    sim.apply(Command(robot="r1", kind="push", task="p", target="b", x=11.0, y=6.0))
    sim.advance(5.0)
    assert robot(sim, "r1").battery < 97.0

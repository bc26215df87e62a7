"""A mission with one task of every type, and a scripted crew that does them all.

Shared by the exactly-once test, the determinism twin run and the rendering test.
"""

from __future__ import annotations

from collections.abc import Callable

from missions.model import Box, Charger, Item, Mission, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import CAMERA, CARRIER, GRIPPER, PUSHER, mission, role, with_battery
from world import WorldSim
from world.space import G


def all_types_mission() -> Mission:
    heavy = 1.5 * PUSHER.force / (G * 0.5)  # needs two pushers
    return mission(
        [("p1", PUSHER, (2.0, 5.0)), ("p2", PUSHER, (2.0, 6.0)),
         ("g1", GRIPPER, (2.0, 8.0)), ("cam", CAMERA, (2.0, 2.0)),
         ("car", CARRIER, (6.0, 10.0)), ("low", with_battery(PUSHER, capacity=100.0), (17.0, 2.0))],
        boxes=[Box("box", (6.0, 5.5), mass=heavy, friction=0.5)],
        items=[Item("item", (5.0, 8.0))],
        zones=[Zone("east", Rect(15.0, 4.5, 17.0, 6.5)), Zone("north", Rect(8.0, 9.5, 10.0, 11.5))],
        chargers=[Charger("chg", (18.0, 2.0))],
        obstacles=[Rect(10.0, 6.8, 11.0, 9.0)],
        tasks=[Task("push", "push", (role("push", count=2),), object="box", target="east"),
               Task("carry", "carry", (role("gripper"),), deps=("push",), object="item",
                    target="east"),
               Task("look", "inspect", (role("camera"),), points=((4.0, 2.0), (8.0, 3.0)),
                    duration=0.5),
               Task("wait", "dwell", (role("push"), role("camera")), deps=("look",),
                    location=(12.0, 3.0), duration=2.0),
               Task("charge", "recharge", (role(),), target="chg"),
               Task("ride", "board", (role("carrier"), role("camera")), deps=("wait",),
                    target="north")],
        mid="alltypes")


Step = tuple[Callable[[WorldSim], bool] | None, list[Command]]


def script() -> list[Step]:
    """(condition to wait for, commands to send when it holds), in order."""
    c = Command
    return [
        (None, [c(robot="p1", kind="push", task="push", target="box", x=16.0, y=5.5),
                c(robot="p2", kind="push", task="push", target="box", x=16.0, y=5.5),
                c(robot="g1", kind="goto", task="carry", x=5.0, y=8.0),
                c(robot="cam", kind="inspect", task="look", x=4.0, y=2.0),
                c(robot="low", kind="dock", task="charge", target="chg")]),
        (lambda s: s.bodies.robots["g1"].arrived,
         [c(robot="g1", kind="grip", task="carry", target="item")]),
        (lambda s: s.bodies.robots["g1"].carrying == "item",
         [c(robot="g1", kind="goto", task="carry", x=15.5, y=4.9)]),
        (lambda s: s.tasks.trackers["look"].seen[0],
         [c(robot="cam", kind="inspect", task="look", x=8.0, y=3.0)]),
        (lambda s: s.tasks.achieved("look"),
         [c(robot="cam", kind="dwell", task="wait", x=12.0, y=3.0, duration=2.0)]),
        (lambda s: s.tasks.achieved("push"),
         [c(robot="p1", kind="dwell", task="wait", x=12.0, y=3.0, duration=2.0),
          c(robot="p2", kind="goto", x=14.0, y=9.0)]),
        (lambda s: s.bodies.robots["g1"].arrived,
         [c(robot="g1", kind="release", task="carry")]),
        (lambda s: s.tasks.achieved("wait"),
         [c(robot="car", kind="goto", task="ride", x=12.0, y=4.0),
          c(robot="p1", kind="goto", x=12.0, y=1.0)]),
        (lambda s: s.bodies.robots["car"].arrived,
         [c(robot="cam", kind="board", task="ride", target="car")]),
        (lambda s: s.bodies.robots["cam"].carrier == "car",
         [c(robot="car", kind="goto", task="ride", x=9.0, y=10.5)]),
        (lambda s: s.tasks.achieved("ride"), [c(robot="cam", kind="alight", task="")]),
    ]


def run_script(sim: WorldSim, timeout: float = 150.0, on_tick=None) -> list:
    """Drive `sim` through `script()`; returns every task event in order."""
    events = []
    steps = script()
    k = 0
    if steps[0][0] is None:
        sim.apply_all(steps[0][1])
        k = 1
    while sim.time < timeout:
        sim.step(4)
        events += sim.drain_task_events()
        if on_tick is not None:
            on_tick(sim)
        if k < len(steps) and steps[k][0](sim):
            sim.apply_all(steps[k][1])
            k += 1
        if k == len(steps) and all(sim.tasks.achieved(t.id) for t in sim.mission.tasks):
            break
    sim.advance(3.0)
    events += sim.drain_task_events()
    return events

"""The nominal push time (missions.timing, which `muster sim`'s world follows and every plan
counts on) against the physics of `muster up`'s world, for one, two and three pushers on a
straight and on a turning way.

With one speed factor for every push (0.5), the world took 1.28-1.65 x the nominal time for
two or three pushers, so `muster sim` ran coalitions' pushes half again as fast as `muster up`
and its makespans could not be a reference for the runs' (the scale issue's 1.3 x target)."""

from __future__ import annotations

import pytest

from missions.model import Box, Rect, Task, Zone
from missions.timing import execution_time
from protocol.messages import Command
from tests.world.builders import PUSHER, mission, role
from world import WorldSim
from world.space import G

LOW, HIGH = 0.75, 1.25  # world time / nominal time


def _push_times(pushers: int, zone: Rect) -> tuple[float, float]:
    """(world seconds from the first contact to achievement, nominal execution time)."""
    mass = (pushers - 0.5) * PUSHER.force / (G * 0.5)  # needs every one of them
    robots = [(f"p{i}", PUSHER, (2.5, 5.2 + 0.6 * i)) for i in range(pushers)]
    m = mission(robots, boxes=[Box("box", (4.0, 6.0), mass=mass, friction=0.5)],
                zones=[Zone("z", zone)],
                tasks=[Task("push", "push", (role("push", count=pushers),), object="box",
                            target="z")])
    sim = WorldSim(m, seed=1)
    goal = m.task_end(m.tasks[0])
    sim.apply_all([Command(robot=rid, kind="push", task="push", target="box", x=goal[0],
                           y=goal[1]) for rid, _, _ in robots])
    started = None
    while sim.time < 300.0 and not sim.tasks.achieved("push"):
        sim.step(4)
        for ev in sim.drain_task_events():
            if ev.state == "started" and started is None:
                started = sim.time
    assert sim.tasks.achieved("push") and started is not None
    return sim.time - started, execution_time(m, m.tasks[0], PUSHER.speed)


@pytest.mark.parametrize("pushers", [1, 2, 3])
@pytest.mark.parametrize("zone", [Rect(15.0, 5.0, 17.0, 7.0), Rect(13.0, 9.0, 15.0, 11.0)],
                         ids=["straight", "turning"])
def test_the_nominal_push_time_is_the_worlds(pushers: int, zone: Rect) -> None:
    world, nominal = _push_times(pushers, zone)
    assert LOW <= world / nominal <= HIGH, (world, nominal)

"""A free robot with nothing to do parks outside the drop zones still in use (agent.parking)."""

from __future__ import annotations

from pathlib import Path

from agent.events import BodyUpdate, Tick
from agent.parking import PARK_CLEAR, PARK_MARGIN, park_spot
from missions.loader import load_mission
from protocol.messages import Command

from agent_kit import bodies, started_core

ROOT = Path(__file__).resolve().parents[2]
WAREHOUSE = load_mission(ROOT / "missions/warehouse.toml")


def zone(mission, zid):
    return next(z.rect for z in mission.arena.zones if z.id == zid)


def test_a_robot_in_a_zone_in_use_parks_just_outside_it():
    m = WAREHOUSE
    (zid,) = {t.target for t in m.tasks if t.target}
    r = zone(m, zid)
    inside = (r.center[0] + 0.3, r.center[1])
    spot = park_spot(m, inside, 0.25, {zid})
    assert spot is not None and not r.contains(*spot, -PARK_MARGIN)
    assert spot[0] > r.xmax  # out on the side it stood
    assert spot[0] - r.xmax <= PARK_CLEAR + 0.25 + 1e-9
    assert park_spot(m, inside, 0.25, set()) is None  # a zone nobody delivers to any more
    assert park_spot(m, (1.0, 1.0), 0.25, {zid}) is None  # far from it: in nobody's way


def test_a_robot_standing_a_metre_off_a_zone_in_use_clears_its_approach():
    """A band of idle robots 0.4-1.9 m off zone west kept a 3-robot push out for 470 s."""
    from missions.generate import random_mission

    m = random_mission(20, 10, seed=1)
    west = zone(m, "west")
    near = (west.center[0], west.ymax + 1.0)
    spot = park_spot(m, near, 0.25, {"west"})
    assert spot is not None and spot[1] - west.ymax >= 2.0


def test_against_a_wall_it_goes_round_the_zone_instead():
    from missions.generate import random_mission

    m = random_mission(20, 10, seed=1)
    west = zone(m, "west")  # against x = 0
    spot = park_spot(m, (0.4, west.center[1]), 0.25, {"west"})
    assert spot is not None and not west.contains(*spot, -PARK_MARGIN)


DROP = """
[mission]
id = "drop"
[arena]
size = [20, 10]
zones = [{id = "bay", rect = [8, 4, 10, 6]}]
[robot_types.walker]
capabilities = {look = 1.0}
[robot_types.gripper]
capabilities = {grip = 1.0}
[[fleet.robots]]
id = "r1"
type = "walker"
pose = [9, 5, 0]
[[fleet.robots]]
id = "r2"
type = "gripper"
pose = [1, 1, 0]
[[items]]
id = "can"
pos = [15, 8]
[[tasks]]
id = "c"
type = "carry"
reqcap = ["grip"]
object = "can"
target = "bay"
"""


def test_an_idle_robot_standing_in_the_drop_zone_drives_out_once():
    from missions.loader import loads_mission

    m = loads_mission(DROP)
    r = zone(m, "bay")
    core, first = started_core(m, "r1")  # a walker: nothing it can do here
    out = list(first)
    for k in range(1, 4):
        out += core.handle_many([BodyUpdate(float(k), 9.0, 5.0, 500.0), Tick(float(k))])
    parks = [c for c in bodies(out, Command) if c.kind == "goto" and not c.task]
    assert len(parks) == 1 and not r.contains(parks[0].x, parks[0].y, -PARK_MARGIN)

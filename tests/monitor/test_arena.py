"""The arena map as text: where things land, and that it fits its panel."""

from __future__ import annotations

from monitor.arena import Grid, arena_map, type_letters
from monitor.events import EventLog
from monitor.state import MissionState
from protocol.messages import ObjectState, RobotState, WorldState
from tests.monitor.statekit import Wire, smoke

W0 = 1000.0


def test_the_grid_keeps_the_arena_shape_and_puts_the_top_first():
    g = Grid(20.0, 10.0, 80, 24)  # a cell: s m across, 2s up
    assert (g.cols, g.rows) == (80, 20)
    assert g.cell(0.0, 0.0) == (0, 19) and g.cell(19.99, 9.99) == (79, 0)
    assert g.cell(-5.0, 50.0) == (0, 0)  # (clamped)


def test_type_letters_are_distinct():
    assert type_letters(smoke()) == {"gripper": "g", "scout": "s"}


def test_robots_objects_zones_and_the_dead_are_drawn_where_they_are():
    s, w = MissionState(smoke(), log=EventLog()), Wire()
    for node in ("r1", "r2", "r3", "world"):
        s.on_liveliness(node, True, W0)
    s.on_message(w.env("world", WorldState(time=5.0, speed=1.0, robots=(
        RobotState(id="r1", x=1.0, y=1.0, theta=0.0, battery=100.0),
        RobotState(id="r2", x=9.0, y=1.0, theta=0.0, battery=100.0),
        RobotState(id="r3", x=5.0, y=9.0, theta=0.0, battery=100.0)),
        objects=(ObjectState(id="box1", x=2.0, y=6.0), ObjectState(id="can1", x=7.0, y=3.0))),
        5.0), W0 + 1)
    s.on_liveliness("r2", False, W0 + 2)
    s.tick(W0 + 3)
    text = arena_map(s, 20, 10).plain.splitlines()
    grid, legend = text[:-1], text[-1]
    g = Grid(10.0, 10.0, 20, 10)
    assert len(grid) == g.rows == 10 and all(len(ln) == g.cols == 20 for ln in grid)

    def at(x: float, y: float) -> str:
        c, r = g.cell(x, y)
        return grid[r][c]

    assert at(1.0, 1.0) == "g" and at(5.0, 9.0) == "s"  # idle: lower case
    assert at(9.0, 1.0) == "✖"  # r2, dead where it was last seen
    assert at(2.0, 6.0) == "■" and at(7.0, 3.0) == "•"  # where the world says, not the start
    assert at(9.5, 8.5) == "·" and at(9.0, 9.0) == "g"  # the goal zone, its initial
    assert "g gripper  s scout" in legend
    sel = arena_map(s, 20, 10, selected="r1").plain.splitlines()
    c, r = g.cell(1.0, 1.0)
    assert sel[r][c] == "@"

"""Execution controllers: resuming the current phase after a cut."""

from __future__ import annotations

from pathlib import Path

from agent.events import Resync
from agent.execution import Body, Controller
from missions.loader import load_mission
from protocol.messages import Command

from agent_kit import bodies, dwell_mission, started_core, task

ROOT = Path(__file__).resolve().parents[2]


def test_a_dwell_at_work_is_commanded_again():
    m = dwell_mission(task("t1", "x", 1, 5))
    ctl = Controller(m, "r1", m.task_by_id["t1"])
    assert ctl.begin(Body()) == [] and ctl.ready
    first = ctl.start(Body(), 1.0)
    again = ctl.resume(Body(), 2.0)
    assert [c.kind for c in first] == [c.kind for c in again] == ["dwell"]


def test_a_carry_whose_item_was_dropped_goes_back_to_fetch_it():
    m = load_mission(ROOT / "missions/push-carry-inspect.toml")
    t = m.task_by_id["carry-cylinder"]
    robot = next(r for r in m.robots if m.robot_type(r.id).has_all(("grip",))).id
    ctl = Controller(m, robot, t, objects={"cylinder": (6.0, 7.0)})
    ctl.phase, ctl.step = "work", 2  # driving to the goal with the item
    (cmd,) = ctl.resume(Body(x=1.0, y=1.0, carrying=""), 10.0)  # the world made it let go
    assert ctl.step == 0 and cmd.kind == "goto" and (cmd.x, cmd.y) == (6.0, 7.0)
    ctl.phase, ctl.step = "work", 2
    (cmd,) = ctl.resume(Body(x=1.0, y=1.0, carrying="cylinder"), 10.0)  # still holds it
    assert ctl.step == 2 and cmd.kind == "goto" and (cmd.x, cmd.y) == m.task_end(t)


def test_a_resync_commands_the_body_again_for_the_task_in_hand():
    m = dwell_mission(task("t1", "x", 1, 5), fleet="a = 1")
    core, actions = started_core(m, "r1")
    assert [c.kind for c in bodies(actions, Command)] == ["dwell"]
    again = core.handle(Resync(3.0))
    assert [c.kind for c in bodies(again, Command)] == ["dwell"]

"""One coalition at a time on a task (world.claims): the world refuses a second coalition's work
on a task another still works, whatever the agents believe."""

from __future__ import annotations

from missions.model import Item, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import GRIPPER, mission, role
from world import WorldSim


def sim3() -> WorldSim:
    m = mission([("g1", GRIPPER, (4.0, 6.0)), ("g2", GRIPPER, (4.0, 8.0)),
                 ("g3", GRIPPER, (4.0, 4.0))],
                items=[Item("it", (6.0, 6.0))], zones=[Zone("dock", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("c1", "carry", (role("gripper"),), object="it", target="dock")])
    return WorldSim(m, seed=3)


def work(rid: str, coalition: str, members: tuple[str, ...] = (), kind: str = "goto",
         task: str = "c1") -> Command:
    return Command(robot=rid, kind=kind, task=task, x=6.0, y=6.0, target="it",
                   coalition=coalition, members=members or (rid,))


def test_a_second_coalition_is_refused_while_the_first_works_the_task():
    sim = sim3()
    assert sim.apply(work("g1", "c1.g1.1"))
    assert not sim.apply(work("g2", "c1.g2.1"))
    assert sim.last_refusal["g2"] == "goto: task c1 held by coalition c1.g1.1 (g1)"
    # the refused body goes on as it was: not on the task, so the world never counts it
    assert sim.bodies.robots["g2"].task == "" and sim.bodies.robots["g2"].coalition == ""
    sim.advance(3.0)
    assert all(set(e.robots) <= {"g1"} for e in sim.drain_task_events())


def test_the_task_is_free_once_its_holders_stop_die_or_turn_away():
    for release in ("stop", "retire", "elsewhere"):
        sim = sim3()
        assert sim.apply(work("g1", "c1.g1.1"))
        if release == "stop":
            assert sim.apply(Command(robot="g1", kind="stop", task="c1", coalition="c1.g1.1"))
        elif release == "retire":
            sim.retire("g1")
        else:
            assert sim.apply(Command(robot="g1", kind="goto", x=1.0, y=1.0))
        assert sim.apply(work("g2", "c1.g2.1")), release


def test_letting_go_and_uncoalitioned_commands_are_never_refused():
    sim = sim3()
    assert sim.apply(work("g1", "c1.g1.1"))
    assert sim.apply(Command(robot="g2", kind="stop", task="c1", coalition="c1.g2.1"))
    assert sim.apply(Command(robot="g2", kind="goto", task="c1", x=6.0, y=7.0))  # (protocol 1.1)


def test_a_coalition_that_includes_every_holder_takes_over():
    sim = sim3()
    assert sim.apply(work("g1", "c1.g1.1", ("g1", "g2")))
    assert sim.apply(work("g2", "c1.g1.1", ("g1", "g2")))
    # formed anew by the same robots: the first member to hear of it is not held back by the
    # other, who still works under the old id
    assert sim.apply(work("g1", "c1.g2.5", ("g1", "g2")))
    assert sim.apply(work("g2", "c1.g2.5", ("g1", "g2")))
    # a coalition missing one of the robots still on the task waits for it to let go
    assert not sim.apply(work("g3", "c1.g3.1", ("g1", "g3")))
    assert "(g2)" in sim.last_refusal["g3"]


def test_other_tasks_are_not_affected():
    sim = sim3()
    assert sim.apply(work("g1", "c1.g1.1"))
    assert sim.apply(work("g2", "x.g2.1", task="other"))


def test_a_stopped_robot_is_on_no_task_any_more():
    """Stopped with its task named, a robot stayed counted on the task (task_event.robots)."""
    sim = sim3()
    assert sim.apply(work("g1", "c1.g1.1"))
    assert sim.bodies.robots["g1"].task == "c1"
    assert sim.apply(Command(robot="g1", kind="stop", task="c1", coalition="c1.g1.1"))
    assert sim.bodies.robots["g1"].task == ""

"""Task events: every type completes, each completion is published exactly once, in order."""

from __future__ import annotations

from collections import Counter

from missions.model import Item, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import GRIPPER, mission, role
from tests.world.scenario import all_types_mission, run_script
from world import WorldSim
from world.tasks import PROGRESS_PERIOD, PROGRESS_STEP, ROBOTS_HZ, TRANSITIONS


def test_every_task_type_is_achieved_exactly_once():
    sim = WorldSim(all_types_mission(), seed=7)
    events = run_script(sim)
    achieved = Counter(e.task for e in events if e.state == "achieved")
    assert achieved == {t.id: 1 for t in sim.mission.tasks}, [(e.task, e.state) for e in events]
    for t in sim.mission.tasks:
        mine = [e for e in events if e.task == t.id]
        assert mine[-1].state == "achieved" and mine[-1].progress == 1.0
        assert mine[-1].remaining == 0.0
        # The published sequence follows the state table.
        assert all(e.state in set(TRANSITIONS.values()) | {"progress"} for e in mine)
    # Precedence: a task is achieved only after its predecessors.
    order = [e.task for e in events if e.state == "achieved"]
    for t in sim.mission.tasks:
        for d in t.deps:
            assert order.index(d) < order.index(t.id)


def test_progress_events_are_rate_limited():
    """Progress alone: a step of PROGRESS_STEP at most once per PROGRESS_PERIOD; a change of
    the robots working at most ROBOTS_HZ times per second (every agent hears every task)."""
    sim = WorldSim(all_types_mission(), seed=7)
    timed = []
    drain = sim.drain_task_events
    sim.drain_task_events = lambda: [timed.append((sim.time, e)) or e for e in drain()]
    run_script(sim)
    for tid in ("push", "carry"):
        mine = [(t, e) for t, e in timed if e.task == tid]
        assert any(e.state == "progress" for _, e in mine)
        for (t0, a), (t1, b) in zip(mine, mine[1:]):
            if b.state != "progress":
                continue
            if b.robots == a.robots:
                assert t1 - t0 >= PROGRESS_PERIOD - 1e-6 and b.progress - a.progress >= \
                    PROGRESS_STEP - 1e-9, (tid, t0, t1, a, b)
            else:
                assert t1 - t0 >= 1.0 / ROBOTS_HZ - 1e-6, (tid, t0, t1)


def test_delivery_before_its_dependency_counts_only_once_the_dependency_is_done():
    m = mission([("g1", GRIPPER, (5.0, 5.0)), ("g2", GRIPPER, (5.0, 7.0))],
                items=[Item("a", (5.0, 5.0)), Item("b", (5.0, 7.0))],
                zones=[Zone("z", Rect(9.0, 4.0, 11.0, 8.0))],
                tasks=[Task("first", "carry", (role("gripper"),), object="a", target="z"),
                       Task("second", "carry", (role("gripper"),), deps=("first",), object="b",
                            target="z")])
    sim = WorldSim(m)
    for rid, it in (("g1", "a"), ("g2", "b")):
        task = "first" if it == "a" else "second"
        sim.apply(Command(robot=rid, kind="grip", task=task, target=it))
    sim.apply(Command(robot="g2", kind="goto", task="second", x=10.0, y=7.0))
    assert sim.run_until(lambda s: s.bodies.robots["g2"].arrived, 20.0)
    sim.apply(Command(robot="g2", kind="release", task="second"))
    sim.advance(2.0)
    assert not sim.tasks.achieved("second")
    sim.apply(Command(robot="g1", kind="goto", task="first", x=10.0, y=5.0))
    assert sim.run_until(lambda s: s.bodies.robots["g1"].arrived, 20.0)
    sim.apply(Command(robot="g1", kind="release", task="first"))
    sim.advance(0.5)
    done = [e.task for e in sim.drain_task_events() if e.state == "achieved"]
    assert done == ["first", "second"]


def test_snapshot_reports_the_task_states():
    sim = WorldSim(all_types_mission(), seed=7)
    run_script(sim)
    snap = sim.snapshot()
    assert snap.role == "world" and snap.node == "world"
    by = {b.task: b for b in snap.tasks}
    assert set(by) == {t.id for t in sim.mission.tasks}
    assert all(b.state == "achieved" and 0.0 <= b.start <= b.end for b in by.values())

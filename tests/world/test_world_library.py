"""Every mission of the library is physically achievable in the world (driven by a scripted crew).

This checks the world's side of each mission file: the boxes move with the pushers the file
asks for, items reach their zones, points get seen, rides and dwells complete, and every task
is achieved exactly once, in precedence order.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from missions.loader import load_mission
from muster.crew import Crew
from world import WorldSim

LIBRARY = sorted((Path(__file__).resolve().parents[2] / "missions").glob("*.toml"))


@pytest.mark.parametrize("path", LIBRARY, ids=[p.stem for p in LIBRARY])
def test_library_mission_is_achieved(path: Path):
    mission = load_mission(path)
    sim = WorldSim(mission, seed=1)
    crew = Crew(sim)
    events = []
    while sim.time < 400.0 and not crew.finished():
        crew.tick()
        sim.step(6)
        events += sim.drain_task_events()
    assert crew.finished(), {t: e.state for t, e in sim.tasks.entries.items()}
    achieved = [e.task for e in events if e.state == "achieved"]
    assert Counter(achieved) == {t.id: 1 for t in mission.tasks}
    for t in mission.tasks:
        for d in t.deps:
            assert achieved.index(d) < achieved.index(t.id)
    assert not sim.rejected, sim.last_refusal  # the crew never asked for the impossible


def test_heavy_boxes_need_the_coalitions_the_file_says():
    """One pusher short, each heavy box of heavy-boxes.toml stays put (and the world says so)."""
    mission = load_mission(Path(__file__).resolve().parents[2] / "missions" / "heavy-boxes.toml")
    for task in mission.tasks:
        if task.type != "push" or task.reqno < 2:
            continue
        sim = WorldSim(mission, seed=1)
        box = mission.box(task.object)
        gx, gy = mission.arena.zone(task.target).rect.center
        pushers = [r.id for r in mission.robots if r.type == "pusher"][:task.reqno - 1]
        from protocol.messages import Command
        for rid in pushers:
            sim.apply(Command(robot=rid, kind="push", task=task.id, target=box.id, x=gx, y=gy))
        sim.advance(40.0)
        st = next(o for o in sim.state().objects if o.id == box.id)
        assert abs(st.x - box.pos[0]) < 0.3 and abs(st.y - box.pos[1]) < 0.3, task.id
        blocked = [e for e in sim.drain_task_events() if e.state == "blocked"]
        assert blocked and blocked[-1].reqno == task.reqno, task.id

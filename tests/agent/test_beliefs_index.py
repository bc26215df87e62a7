"""Beliefs' incremental indexes read what a scan of the beliefs would (issue 17)."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from agent.beliefs import Beliefs
from missions.generate import random_mission


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), tasks=st.integers(1, 40))
def test_predecessor_counts_follow_the_achievements(seed, tasks):
    m = random_mission(tasks, 4, seed=seed)
    b = Beliefs(m, m.robots[0].id)
    order = [t.id for t in m.tasks]
    random.Random(seed).shuffle(order)
    for k, tid in enumerate(order):
        for t in m.tasks:
            left = sum(1 for d in set(t.deps) if not b.tasks[d].achieved)
            assert b.undone_deps()[t.id] == left
            assert b.deps_done(t) == (left == 0)
        b.mark_achieved(tid, float(k))
        b.mark_achieved(tid, float(k) + 1.0)  # (a second report of it counts once)
    assert all(n == 0 for n in b.undone_deps().values())


def test_counts_follow_achievements_set_directly_and_taken_back():
    m = random_mission(30, 4, seed=7)
    b = Beliefs(m, m.robots[0].id)
    dep = next(t for t in m.tasks if t.deps)
    first = b.tasks[dep.deps[0]]
    before = b.facts_version
    first.achieved = True  # (as a test or a snapshot sets it, past mark_achieved)
    assert b.undone_deps()[dep.id] == len(set(dep.deps)) - 1
    first.achieved = False
    assert b.undone_deps()[dep.id] == len(set(dep.deps))
    first.started_at = 2.0
    assert b.facts_version == before + 3
    first.world_robots = ("r1",)  # (not a fact the deviation watch reads)
    assert b.facts_version == before + 3


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), tasks=st.integers(1, 30))
def test_the_plan_s_tasks_and_the_achieved_ones_follow_every_fact(seed, tasks):
    from agent.classify import Classifier

    m = random_mission(tasks, 4, seed=seed)
    b = Beliefs(m, m.robots[0].id)
    for r in m.robots:
        b.peer_joined(r.id)
    cls = Classifier(b)
    rng = random.Random(seed)
    for step in range(12):
        ts = b.tasks[rng.choice([t.id for t in m.tasks])]
        what = rng.random()
        if what < 0.3:
            ts.started_at = float(step)
        elif what < 0.6:
            b.mark_achieved(ts.task.id, float(step))
        elif what < 0.7:
            ts.started_at = -1.0  # (given up: free to plan again)
        elif what < 0.8 and len(b.alive) > 1:
            b.peer_lost(sorted(b.alive - {b.me})[0])
        assert cls.eligible_for_plan() == cls._eligible_for_plan()
        assert b.achieved_ids() == tuple(sorted(t for t, s in b.tasks.items() if s.achieved))


def test_the_coalition_indexes_follow_births_deaths_and_members():
    from agent.coalition import Coalition

    m = random_mission(12, 6, seed=1)
    b = Beliefs(m, m.robots[0].id)
    tids = [t.id for t in m.tasks]

    def add(aid, task, members, at):
        b.coalitions[aid] = Coalition(task, aid, leader=members[0],
                                      members={r: 0 for r in members}, formed_at=at)
        b.version += 1

    add("a2", tids[0], ["r2"], 2.0)
    add("a1", tids[0], ["r1"], 1.0)
    assert b.live_coalition(tids[0]).auction_id == "a1"  # the older one holds the task
    ordered = b._ordered
    b.coalitions["a1"].members["r3"] = 0  # (a join: the same coalitions)
    b.version += 1
    assert [c.auction_id for c in b.commitments("r3")] == ["a1"]
    assert b._ordered is ordered  # (nothing sorted again for a join)
    b.coalitions["a1"].move("disbanded", 3.0)
    b.version += 1
    assert b.live_coalition(tids[0]).auction_id == "a2" and "a1" in b.ended
    assert b.commitments("r3") == [] and "a1" not in b.coalitions
    add("a0", tids[0], ["r4"], 0.5)
    assert b.live_coalition(tids[0]).auction_id == "a0"
    assert b.busy_robots() == {"r2", "r4"}

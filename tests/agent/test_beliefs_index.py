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

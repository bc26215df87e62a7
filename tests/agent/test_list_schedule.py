"""The robots-mode list schedule: roles with many candidates, evaluated on arrays, choose
exactly the robots the loop over candidates chooses (issue 17: decisions stay the same)."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from agent import list_schedule
from agent.lookahead import _robot_plan, fixed_tasks
from missions.generate import random_mission

from agent_kit import started_core


def _plan(core, seed: int, vector_min: int, monkeypatch) -> dict:
    monkeypatch.setattr(list_schedule, "VECTOR_MIN", vector_min)
    got = _robot_plan(core.b, core.cls, 3.0, 8, seed, fixed_tasks(core.b, 3.0))
    return {t: (pt.start, pt.finish, pt.members) for t, pt in got.tasks.items()}


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), tasks=st.integers(4, 40), robots=st.integers(2, 30))
def test_roles_on_arrays_choose_the_robots_the_loop_chooses(seed, tasks, robots):
    import pytest

    m = random_mission(tasks, robots, seed=seed)
    core, _ = started_core(m, m.robots[0].id)
    rng = random.Random(seed)
    for r in rng.sample([r.id for r in m.robots], k=min(3, len(m.robots))):
        for t in rng.sample([t.id for t in m.tasks], k=min(3, len(m.tasks))):
            core.b.tasks[t].penalized.add(r)  # (a failed robot comes last: ranks shift)
    with pytest.MonkeyPatch.context() as mp:
        loop = _plan(core, seed, 10**9, mp)
        arrays = _plan(core, seed, 1, mp)  # every role on arrays
    assert arrays == loop


def test_a_large_fleet_plans_on_arrays_as_in_the_loop(monkeypatch):
    m = random_mission(150, 80, seed=3)
    core, _ = started_core(m, m.robots[0].id)
    calls = []
    real = list_schedule._role_on_arrays
    monkeypatch.setattr(list_schedule, "_role_on_arrays",
                        lambda *a: calls.append(1) or real(*a))
    arrays = _plan(core, 3, list_schedule.VECTOR_MIN, monkeypatch)
    assert calls  # (80 robots: the roles most can fill went through the arrays)
    assert arrays == _plan(core, 3, 10**9, monkeypatch)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), tasks=st.integers(1, 120))
def test_drawn_orders_on_arrays_are_the_loop_s_orders(seed, tasks):
    import pytest

    from agent.lookahead import _latest_finish

    m = random_mission(tasks, 6, seed=seed)
    graph = list_schedule.Graph({t.id: t for t in m.tasks})
    prio = _latest_finish(m, {t.id: t for t in m.tasks}, {}, 0.0)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(list_schedule, "ARRAY_DRAWS_MIN", 10**9)
        loop = [list_schedule.activity_order(graph, prio, random.Random(seed + k))
                for k in range(3)]
        mp.setattr(list_schedule, "ARRAY_DRAWS_MIN", 1)
        arrays = [list_schedule.activity_order(graph, prio, random.Random(seed + k))
                  for k in range(3)]
    assert arrays == loop


def test_the_priority_order_takes_the_least_latest_finish_first():
    m = random_mission(60, 6, seed=5)
    tasks = {t.id: t for t in m.tasks}
    from agent.lookahead import _latest_finish

    prio = _latest_finish(m, tasks, {}, 0.0)
    order = list_schedule.activity_order(list_schedule.Graph(tasks), prio, None)
    done: set[str] = set()
    for t in order:  # each pick is the least among those whose predecessors are placed
        ready = [u for u in tasks if u not in done and all(d in done for d in tasks[u].deps)]
        assert t == min(ready, key=lambda u: (prio[u], u))
        done.add(t)

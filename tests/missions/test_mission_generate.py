"""Generators: valid, deterministic per seed, the sizes benchmarks ask for."""

from __future__ import annotations

import math
from collections import Counter

import pytest

from missions.fleet import CLEARANCE
from missions.generate import ALL_KINDS, arena_for, random_mission, survey_mission, \
    warehouse_like
from missions.summary import summarize
from missions.validate import validate_mission


def test_deterministic_and_seed_sensitive() -> None:
    a = random_mission(40, 8, seed=11)
    assert a == random_mission(40, 8, seed=11)
    assert a != random_mission(40, 8, seed=12)


def test_hundred_tasks_mix_types_and_coalitions() -> None:
    m = random_mission(100, 10, seed=1, max_reqno=3)
    assert len(m.tasks) == 100 and len(m.robots) == 10
    assert validate_mission(m) == []
    kinds = Counter(t.type for t in m.tasks)
    assert set(kinds) == {"push", "carry", "inspect", "dwell"}
    assert max(t.reqno for t in m.tasks) >= 3 and any(len(t.roles) > 1 for t in m.tasks)
    assert summarize(m).depth > 2  # a real DAG, not a flat list


def test_fifty_robots() -> None:
    m = random_mission(20, 50, seed=5)
    assert len(m.robots) == 50 and len({r.pose for r in m.robots}) == 50


def test_the_arena_grows_with_the_fleet_and_every_robot_starts_clear() -> None:
    """A thousand robots among two thousand objects: they no longer fit 20 x 20 m (the
    generator ground for minutes placing them there, then stacked them on the objects)."""
    assert arena_for(30) == (20.0, 20.0) and arena_for(120) == (40.0, 40.0)
    m = random_mission(3000, 1000, seed=3)
    assert (m.arena.width, m.arena.height) == arena_for(1000)
    objects = [b.pos for b in m.boxes] + [i.pos for i in m.items]
    for r in m.robots:
        assert all(math.dist(r.pose[:2], o) >= CLEARANCE for o in objects), r.id
    assert len({r.pose for r in m.robots}) == 1000


def test_kinds_limited_to_what_fleet_can_do() -> None:
    m = random_mission(30, 1, seed=2, kinds=ALL_KINDS)  # one gripper: no camera tasks
    assert not {"inspect", "board"} & {t.type for t in m.tasks}
    with pytest.raises(ValueError):
        random_mission(5, 2, seed=0, kinds=("inspect",))
    with pytest.raises(ValueError):
        random_mission(5, 2, seed=0, kinds=("fly",))


def test_all_kinds() -> None:
    m = random_mission(60, 6, seed=4, kinds=ALL_KINDS)
    assert {t.type for t in m.tasks} == set(ALL_KINDS)


def test_warehouse_like() -> None:
    m = warehouse_like(25, 6, seed=9)
    assert len(m.tasks) == 25 and {t.type for t in m.tasks} == {"carry"}
    centre = m.arena.zone("centre").rect
    assert not any(centre.contains(*i.pos) for i in m.items)
    assert m == warehouse_like(25, 6, seed=9)


def test_survey_mission_is_the_survey_scenario() -> None:
    """SURVEY §3: 50 identical robots in three capability groups, five single-place subtasks
    of 10 robots each (all robots converge), random starts; valid and seeded."""
    m = survey_mission()
    assert m == survey_mission() and m != survey_mission(seed=1)
    assert validate_mission(m) == []
    assert len(m.robots) == 50 and (m.arena.width, m.arena.height) == arena_for(50)
    assert len({r.pose for r in m.robots}) == 50
    assert [t.id for t in m.tasks] == ["t1", "t2", "t3", "t4", "t5"]
    assert all(t.type == "dwell" and t.reqno == 10 and t.location and not t.deps
               for t in m.tasks)
    assert sum(t.reqno for t in m.tasks) == len(m.robots)
    high, medium, low = (m.robot_types[g] for g in ("high", "medium", "low"))
    assert 1.0 >= high.capabilities["work"] > medium.capabilities["work"] \
        > low.capabilities["work"] >= 0.1
    bodies = {(t.speed, t.force, t.radius, t.mass) for t in m.robot_types.values()}
    assert len(bodies) == 1  # "robots are assumed to be identical"
    assert set(Counter(r.type for r in m.robots)) == {"high", "medium", "low"}


def test_survey_mission_sizes() -> None:
    m = survey_mission(10, 2, seed=3)
    assert len(m.robots) == 10 and [t.reqno for t in m.tasks] == [5, 5]
    assert (m.arena.width, m.arena.height) == arena_for(10)
    with pytest.raises(ValueError):
        survey_mission(3, 4)
    with pytest.raises(ValueError):
        survey_mission(3, 0)

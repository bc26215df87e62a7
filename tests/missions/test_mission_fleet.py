"""`--robots N`: proportional resizing, minimum counts for the tasks, deterministic poses."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missions.errors import MissionError
from missions.fleet import apportion, fleet_counts, minimum_counts, spread_poses, with_fleet_size
from missions.generate import random_mission
from missions.loader import load_mission, loads_mission
from missions.model import Arena, Rect
from missions_testkit import BASE, ROOT, mutate


def test_resize_keeps_proportions_and_names() -> None:
    m = loads_mission(mutate("gripper = 2\nscout = 1", "gripper = 4\nscout = 2"))
    r = with_fleet_size(m, 9)
    assert fleet_counts(r) == {"gripper": 6, "scout": 3}
    assert [x.id for x in r.robots] == [f"r{i}" for i in range(1, 10)]
    assert [x.type for x in r.robots] == ["gripper"] * 6 + ["scout"] * 3
    assert r.tasks == m.tasks and r.robot_types == m.robot_types
    assert with_fleet_size(m, 9) == r  # deterministic


def test_largest_remainder() -> None:
    assert apportion({"a": 1, "b": 1, "c": 1}, 4, {}) == {"a": 2, "b": 1, "c": 1}
    assert apportion({"a": 5, "b": 3, "c": 2}, 7, {}) == {"a": 4, "b": 2, "c": 1}
    assert apportion({"a": 10, "b": 1}, 3, {"b": 2}) == {"a": 1, "b": 2}


def test_minimum_keeps_needed_types() -> None:
    # Only the scout has a camera and only grippers grip: both stay even when N is small.
    m = loads_mission(mutate("gripper = 2\nscout = 1", "gripper = 10\nscout = 1"))
    assert minimum_counts(m) == {"gripper": 1, "scout": 1}
    r = with_fleet_size(m, 2)
    assert fleet_counts(r) == {"gripper": 1, "scout": 1}


def test_too_few_robots() -> None:
    m = loads_mission(BASE)
    with pytest.raises(MissionError) as info:
        with_fleet_size(m, 1)
    assert "too few" in str(info.value) and "1 gripper, 1 scout" in str(info.value)
    with pytest.raises(MissionError):
        with_fleet_size(m, 0)


def test_resized_fleet_must_meet_reqno() -> None:
    # 'meet' needs 2 robots of any type: with N=2 it still works; a task needing 3 grippers
    # cannot be met with N=3 split 2:1.
    m = loads_mission(mutate('reqcap = ["grip"]\nobject', 'reqcap = ["grip"]\nreqno = 2\nobject'))
    assert fleet_counts(with_fleet_size(m, 3)) == {"gripper": 2, "scout": 1}
    heavy = load_mission(ROOT / "missions" / "heavy-boxes.toml")
    with pytest.raises(MissionError) as info:
        with_fleet_size(heavy, 2)
    assert "push-pallet" in str(info.value) and "--robots 2" in str(info.value)


def test_start_zone_respected() -> None:
    m = loads_mission(mutate("scout = 1", 'scout = 1\nstart = "home"'))
    home = m.arena.zone("home").rect
    assert all(home.contains(*r.pose[:2]) for r in with_fleet_size(m, 7).robots)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 80), w=st.floats(2, 40), h=st.floats(2, 40),
       obstacle=st.booleans())
def test_spread_poses_inside_and_clear(n: int, w: float, h: float, obstacle: bool) -> None:
    obstacles = (Rect(w * 0.3, h * 0.3, w * 0.5, h * 0.5),) if obstacle else ()
    arena = Arena(w, h, obstacles=obstacles)
    poses = spread_poses(arena, n)
    assert len(poses) == n and len(set(poses)) == n
    assert all(arena.inside(x, y) and t == 0.0 for x, y, t in poses)
    if obstacle:
        assert not any(obstacles[0].contains(x, y) for x, y, _ in poses)
    assert spread_poses(arena, n) == poses


def test_a_sliver_of_an_arena_still_gets_its_poses() -> None:
    """1e6 m by 1 cm asked for a grid of millions of columns (a MemoryError, found by the
    loader's mutation test): the grid is bounded by the cells it needs."""
    from missions.fleet import _grid

    arena = Arena(1e6, 0.01)
    assert len(_grid(Rect(0.0, 0.0, 1e6, 0.01), 3)) <= 4 * 3 + 64  # (was 17,321 cells)
    poses = spread_poses(arena, 3)
    assert len(poses) == 3 and all(arena.inside(x, y) for x, y, _ in poses)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 40))
def test_resize_random_missions(seed: int, n: int) -> None:
    m = random_mission(15, 6, seed=seed, max_reqno=2)
    if n < len(m.robots):
        try:
            r = with_fleet_size(m, n)
        except MissionError as exc:
            assert "--robots" in str(exc)
            return
    else:
        r = with_fleet_size(m, n)  # every type keeps at least its count: always feasible
        assert all(fleet_counts(r)[t] >= c for t, c in fleet_counts(m).items())
    assert len(r.robots) == n
    assert set(fleet_counts(r)) <= set(fleet_counts(m))

"""Random start poses (`bench team-size`, DPTSS Fig. 1: "the robot locations are randomly
determined"): inside the walls, clear of obstacles, objects and target zones, apart from each
other, the same for one seed; the items stay where the mission puts them."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from missions.errors import MissionError
from missions.fleet import CLEARANCE, fleet_counts, random_poses, with_random_starts
from missions.loader import load_mission
from missions.model import Arena, Rect

ROOT = Path(__file__).resolve().parents[2]
WAREHOUSE = ROOT / "missions" / "warehouse.toml"


def test_poses_are_inside_clear_and_apart() -> None:
    wall = Rect(4.0, 4.0, 6.0, 6.0)
    arena = Arena(10.0, 10.0, obstacles=(wall,))
    keep_out, item = Rect(0.0, 0.0, 2.0, 2.0), (8.0, 8.0)
    poses = random_poses(arena, 30, seed=3, radius=0.25, avoid=[item], keep_out=[keep_out])
    assert len(poses) == 30
    for x, y, theta in poses:
        assert 0.25 <= x <= 9.75 and 0.25 <= y <= 9.75 and theta == 0.0
        assert not wall.contains(x, y, -CLEARANCE)  # (a negative margin grows the rect)
        assert not keep_out.contains(x, y, -0.25)
        assert math.dist((x, y), item) >= CLEARANCE
    gaps = [math.dist(a[:2], b[:2]) for i, a in enumerate(poses) for b in poses[i + 1:]]
    assert min(gaps) >= 0.5


def test_one_seed_one_draw_another_seed_another() -> None:
    arena = Arena(10.0, 10.0)
    assert random_poses(arena, 5, seed=1) == random_poses(arena, 5, seed=1)
    assert random_poses(arena, 5, seed=1) != random_poses(arena, 5, seed=2)


def test_too_many_robots_for_the_floor_is_refused() -> None:
    with pytest.raises(ValueError, match="do not fit"):
        random_poses(Arena(1.0, 1.0), 5, seed=0)


def test_the_fleet_resized_at_random_starts_keeps_items_and_types() -> None:
    m = load_mission(str(WAREHOUSE))
    a, b = with_random_starts(m, 7, seed=0), with_random_starts(m, 7, seed=1)
    assert fleet_counts(a) == {"gripper": 7} and a.items == m.items == b.items
    assert [r.pose for r in a.robots] != [r.pose for r in b.robots]
    assert with_random_starts(m, 7, seed=0) == a
    centre = m.arena.zone("centre").rect
    assert not any(centre.contains(r.pose[0], r.pose[1]) for r in a.robots)
    # Not only the parking strip the file's fleet starts in: the whole arena.
    assert max(r.pose[1] for r in a.robots + b.robots) > m.arena.zone("parking").rect.ymax


def test_resizing_errors_still_come_as_mission_errors() -> None:
    with pytest.raises(MissionError, match="at least 1"):
        with_random_starts(load_mission(str(WAREHOUSE)), 0, seed=0)

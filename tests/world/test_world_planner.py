"""Global paths around static obstacles (visibility graph over inflated rectangles)."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from missions.model import Rect
from world.geometry import inflate, segment_crosses, strictly_inside
from world.planner import CLEARANCE, Planner

W, H, R = 20.0, 12.0, 0.25

rects = st.builds(lambda x, y, w, h: Rect(x, y, x + w, y + h), st.floats(2.0, 15.0),
                  st.floats(1.0, 8.0), st.floats(0.3, 3.0), st.floats(0.3, 3.0))
points = st.tuples(st.floats(0.5, W - 0.5), st.floats(0.5, H - 0.5))


def test_straight_line_when_nothing_is_in_the_way():
    p = Planner(W, H, (Rect(5, 5, 6, 6),), R)
    assert p.path((1.0, 1.0), (10.0, 1.0)) == [(10.0, 1.0)]


def test_goes_round_a_wall_between_start_and_goal():
    wall = Rect(9.0, 0.0, 10.0, 9.0)
    path = Planner(W, H, (wall,), R).path((5.0, 4.0), (15.0, 4.0))
    assert len(path) >= 2 and path[-1] == (15.0, 4.0)
    assert all(p[1] > 9.0 for p in path[:-1])  # over the top of the wall


def samples(a, b, n=60):
    return [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n + 1)]


@settings(max_examples=60, deadline=None)
@given(obstacles=st.lists(rects, max_size=4), start=points, goal=points)
def test_paths_keep_clear_of_every_obstacle(obstacles, start, goal):
    planner = Planner(W, H, tuple(obstacles), R)
    grown = [inflate(o, R + CLEARANCE - 1e-3) for o in obstacles]
    if any(strictly_inside(g, *start) or strictly_inside(g, *goal) for g in grown):
        return  # starting or ending inside an obstacle's margin: anything goes
    path = planner.path(start, goal)
    assert path[-1] == goal
    legs = list(zip([start] + path[:-1], path))
    if len(path) > 1 or planner.clear(start, goal):
        for a, b in legs:
            for q in samples(a, b):
                assert not any(strictly_inside(g, *q) for g in grown), (a, b, q)
    # Never longer than going round everything by a wide margin.
    assert sum(math.dist(a, b) for a, b in legs) < 4 * (W + H)


@given(r=rects, a=points, b=points)
def test_segment_crossing_agrees_with_sampling(r, a, b):
    if math.dist(a, b) < 1e-3:
        return  # a point, not a segment
    hit = any(strictly_inside(r, *q, eps=1e-6) for q in samples(a, b, 400))
    if hit:
        assert segment_crosses(r, a, b)

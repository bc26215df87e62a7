"""Small plane-geometry helpers shared by the planner, the controllers and the task physics.

Plain floats and tuples, no numpy: these run on a handful of values per call, where numpy's
per-call overhead would dominate.
"""

from __future__ import annotations

import math

from missions.model import Point, Rect


def rect_distance(r: Rect, x: float, y: float) -> float:
    """Distance from (x, y) to the rectangle `r`; 0 inside it."""
    dx = max(r.xmin - x, 0.0, x - r.xmax)
    dy = max(r.ymin - y, 0.0, y - r.ymax)
    return math.hypot(dx, dy)


def inflate(r: Rect, margin: float) -> Rect:
    return Rect(r.xmin - margin, r.ymin - margin, r.xmax + margin, r.ymax + margin)


def strictly_inside(r: Rect, x: float, y: float, eps: float = 1e-9) -> bool:
    return r.xmin + eps < x < r.xmax - eps and r.ymin + eps < y < r.ymax - eps


def segment_crosses(r: Rect, a: Point, b: Point, eps: float = 1e-6) -> bool:
    """True when the segment a-b passes through the interior of `r` (Liang-Barsky clipping).

    Touching an edge or running along it does not count, so paths through inflated corners
    (the planner's nodes) stay valid.
    """
    x0, y0 = a
    dx, dy = b[0] - x0, b[1] - y0
    t0, t1 = 0.0, 1.0
    for p, q in ((-dx, x0 - r.xmin), (dx, r.xmax - x0), (-dy, y0 - r.ymin), (dy, r.ymax - y0)):
        if p == 0.0:
            if q <= eps:  # parallel to this edge and outside (or on) it
                return False
            continue
        t = q / p
        if p < 0.0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return False
    # Clipped piece must have some length and lie strictly inside, not just graze a side.
    if (t1 - t0) * math.hypot(dx, dy) <= eps:
        return False
    tm = (t0 + t1) / 2.0
    return strictly_inside(r, x0 + tm * dx, y0 + tm * dy, eps)


def wrap_angle(a: float) -> float:
    """Angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi

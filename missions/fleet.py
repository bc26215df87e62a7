"""Fleet placement and resizing: deterministic start poses, and the `--robots N` override."""

from __future__ import annotations

import math
import random
from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import replace

from .errors import MissionError, Problem
from .model import Arena, Mission, Point, Rect, Robot

CLEARANCE = 0.5  # m kept between a start pose and obstacles, boxes and items
GAP = 0.1  # m between the bodies of two robots drawn at random starts
DRAWS_PER_ROBOT = 2000  # tries before an arena is declared too crowded for random starts


def spread_poses(arena: Arena, n: int, region: Rect | None = None,
                 avoid: Sequence[Point] = ()) -> list[tuple[float, float, float]]:
    """`n` poses (theta 0) on a regular grid over `region` (default: the whole arena).

    Grid cells whose centre lies in an obstacle or near an object are skipped by refining the
    grid; the result depends only on the arguments.
    """
    if n <= 0:
        return []
    r = region or Rect(0.0, 0.0, arena.width, arena.height)
    if r.xmax <= r.xmin or r.ymax <= r.ymin:
        return [(r.xmin, r.ymin, 0.0)] * n
    grid: list[Point] = []
    near = _ByX(avoid)
    for cells in range(n, 4 * n + 64):
        grid = _grid(r, cells)
        free = [p for p in grid if not _blocked(p, arena, near)]
        if len(free) >= n:
            return [(x, y, 0.0) for x, y in free[:n]]
    return [(x, y, 0.0) for x, y in grid[:n]]  # crowded arena: accept blocked cells


def _grid(r: Rect, cells: int) -> list[Point]:
    w, h = r.size
    # (bounded: a sliver of an arena, 1e6 m by 1 cm, asked for ~1e7 columns and ran out of
    # memory; a grid never needs more columns than a row of every cell and the margin)
    cols = min(max(1, round(math.sqrt(cells * w / h))), 4 * cells + 64)
    rows = math.ceil(cells / cols)
    pts = [(r.xmin + (c + 0.5) * w / cols, r.ymin + (row + 0.5) * h / rows)
           for row in range(rows) for c in range(cols)]
    return [(round(x, 3), round(y, 3)) for x, y in pts]


def _blocked(p: Point, arena: Arena, avoid: _ByX) -> bool:
    x, y = p
    if any(o.xmin - CLEARANCE <= x <= o.xmax + CLEARANCE
           and o.ymin - CLEARANCE <= y <= o.ymax + CLEARANCE for o in arena.obstacles):
        return True
    return avoid.near(x, y)


class _ByX:
    """Points sorted by x: those within CLEARANCE of (x, y) are found among the few within
    CLEARANCE in x (a thousand robots among two thousand objects, tried on ninety grids).
    Plain Python: every agent process loads its mission, and numpy would cost each 200 ms."""

    def __init__(self, points: Sequence[Point]):
        self.pts = sorted(points)
        self.xs = [q[0] for q in self.pts]

    def near(self, x: float, y: float) -> bool:
        i = bisect_left(self.xs, x - CLEARANCE)
        j = bisect_right(self.xs, x + CLEARANCE)
        return any(math.hypot(x - a[0], y - a[1]) < CLEARANCE for a in self.pts[i:j])


def counted_robots(counts: dict[str, int], arena: Arena, region: Rect | None = None,
                   avoid: Sequence[Point] = ()) -> list[Robot]:
    """Robots r1..rN for `counts` (type -> count, in the order given), poses spread."""
    total = sum(counts.values())
    poses = spread_poses(arena, total, region, avoid)
    types = [name for name, n in counts.items() for _ in range(n)]
    return [Robot(f"r{i + 1}", t, poses[i]) for i, t in enumerate(types)]


def object_positions(mission: Mission) -> list[Point]:
    """Where start poses must keep clear of (boxes and items)."""
    return [b.pos for b in mission.boxes] + [i.pos for i in mission.items]


def fleet_counts(mission: Mission) -> dict[str, int]:
    """Robots per type, in robot_types order (types without robots omitted)."""
    counts = {name: 0 for name in mission.robot_types}
    for r in mission.robots:
        counts[r.type] = counts.get(r.type, 0) + 1
    return {name: n for name, n in counts.items() if n}


def minimum_counts(mission: Mission) -> dict[str, int]:
    """Per type, the robots some task needs from that type alone.

    A role that only one fleet type can fill needs `count` robots of it; one task's roles add up
    (a robot fills one role). Roles open to several types set no per-type minimum; the full
    feasibility check after resizing catches what this misses.
    """
    present = fleet_counts(mission)
    need = {name: 0 for name in present}
    for task in mission.tasks:
        per_task = {name: 0 for name in present}
        for role in task.roles:
            able = [n for n in present if mission.robot_types[n].has_all(role.caps)]
            if len(able) == 1:
                per_task[able[0]] += role.count
        for name, n in per_task.items():
            need[name] = max(need[name], n)
    return need


def apportion(counts: dict[str, int], n: int, minimum: dict[str, int]) -> dict[str, int]:
    """Split `n` over the types in proportion to `counts` (largest remainder), respecting
    `minimum` where `n` allows; ties go to the type listed first."""
    total = sum(counts.values())
    quota = {t: n * c / total for t, c in counts.items()}
    out = {t: math.floor(q) for t, q in quota.items()}
    order = sorted(counts, key=lambda t: (-(quota[t] - out[t]), list(counts).index(t)))
    for t in order[: n - sum(out.values())]:
        out[t] += 1
    for t in counts:
        out[t] = max(out[t], minimum.get(t, 0))
    while sum(out.values()) > n:
        # Take back from the type furthest above its fair share that can spare one.
        spare = [t for t in counts if out[t] > max(minimum.get(t, 0), 0)]
        if not spare:
            break
        t = max(spare, key=lambda t: (out[t] - quota[t], -list(counts).index(t)))
        out[t] -= 1
    return out


def with_fleet_size(mission: Mission, n: int) -> Mission:
    """`mission` with `n` robots (r1..rN in type order, spread poses), for `--robots N`.

    Raises MissionError when n < 1, when the tasks need more robots than n, or when the resized
    fleet cannot meet some task (each problem says which).
    """
    from .validate import validate_mission  # here: validate imports nothing of the fleet

    where = mission.source or mission.id
    if n < 1:
        raise MissionError([Problem(where, "--robots", f"expected at least 1 robot, got {n}")])
    counts = fleet_counts(mission)
    if not counts:
        raise MissionError([Problem(where, "fleet", "the mission has no robots to resize")])
    minimum = minimum_counts(mission)
    if sum(minimum.values()) > n:
        detail = ", ".join(f"{m} {t}" for t, m in minimum.items() if m)
        raise MissionError([Problem(where, "--robots", f"{n} robots are too few: the tasks need at "
                                    f"least {sum(minimum.values())} ({detail})")])
    sizes = apportion(counts, n, minimum)
    region = mission.arena.zone(mission.start_zone).rect if mission.start_zone else None
    fleet = counted_robots({t: sizes[t] for t in counts}, mission.arena, region,
                           object_positions(mission))
    resized = replace(mission, robots=tuple(fleet))
    problems = validate_mission(resized)
    if problems:
        raise MissionError([Problem(p.file, p.where, f"with --robots {n}: {p.message}")
                            for p in problems])
    return resized


def random_poses(arena: Arena, n: int, seed: int, radius: float = 0.25,
                 avoid: Sequence[Point] = (), keep_out: Sequence[Rect] = ()
                 ) -> list[tuple[float, float, float]]:
    """`n` poses (theta 0) drawn uniformly over the arena from `seed`: each robot's body
    inside the walls, CLEARANCE from obstacles and from the `avoid` points (objects), outside
    the `keep_out` rects (target zones: a robot parked there would start on the delivery
    spot), and no two robots closer than two radii and a GAP (overlapping bodies).

    The draw depends only on the arguments. Raises ValueError when `n` robots do not fit
    (DRAWS_PER_ROBOT rejected draws in a row).
    """
    rng = random.Random(seed)
    near = _ByX(avoid)
    apart = 2.0 * radius + GAP
    out: list[tuple[float, float, float]] = []
    misses = 0
    while len(out) < n:
        p = (round(rng.uniform(radius, arena.width - radius), 3),
             round(rng.uniform(radius, arena.height - radius), 3))
        if _free(p, arena, near, keep_out, radius) and all(
                math.hypot(p[0] - q[0], p[1] - q[1]) >= apart for q in out):
            out.append((p[0], p[1], 0.0))
            misses = 0
            continue
        misses += 1
        if misses >= DRAWS_PER_ROBOT:
            raise ValueError(f"{n} robots do not fit at random starts in the "
                             f"{arena.width:g} x {arena.height:g} m arena ({len(out)} placed)")
    return out


def _free(p: Point, arena: Arena, near: _ByX, keep_out: Sequence[Rect], radius: float) -> bool:
    if _blocked(p, arena, near):
        return False
    return not any(r.xmin - radius <= p[0] <= r.xmax + radius
                   and r.ymin - radius <= p[1] <= r.ymax + radius for r in keep_out)


def target_zones(mission: Mission) -> list[Rect]:
    """The zones some task delivers to (push, carry and board targets)."""
    zones = {z.id: z.rect for z in mission.arena.zones}
    return [zones[t.target] for t in mission.tasks if t.target in zones]


def with_random_starts(mission: Mission, n: int, seed: int) -> Mission:
    """`mission` with `n` robots as `--robots N` sizes its fleet (types in proportion), each
    at a random start drawn from `seed` over the whole arena (`random_poses`, clear of its
    obstacles, objects and target zones); everything else, items included, as it was.

    Raises MissionError as `with_fleet_size` does, and when the robots do not fit.
    """
    resized = with_fleet_size(mission, n)
    radius = max(mission.robot_types[r.type].radius for r in resized.robots)
    try:
        poses = random_poses(mission.arena, n, seed, radius, object_positions(mission),
                             target_zones(mission))
    except ValueError as exc:
        raise MissionError([Problem(mission.source or mission.id, "--robots", str(exc))]) from None
    robots = tuple(replace(r, pose=pose) for r, pose in zip(resized.robots, poses))
    # (the start zone no longer says where the robots are: they start anywhere)
    return replace(resized, robots=robots, start_zone="")

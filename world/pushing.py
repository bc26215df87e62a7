"""Pushing: how the pushers of one box get behind it and drive it to its goal together.

A box is pushed square on one face, along that face's inward normal (pushing a corner or a
slanted face makes the pushers slide off and the box spin), so it travels to its goal in a
staircase, one box axis at a time. All pushers of a box share one plan per control tick: the
face, and a slot for each pusher behind it (side by side across the face, further rows behind
the first, transmitting their force through the robots ahead). Whether the box then moves is
the physics' business: the sum of the pushers' forces against the box's ground friction.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from missions.model import Point

from .bodies import BoxBody, RobotBody
from .planner import Planner

ARRIVE_GAIN = 2.0  # 1/s, as the controller's
PUSH_SPEED = 0.6  # fraction of max speed while pushing
PUSH_DONE = 0.06  # m: the box is this close to its goal point along both of its axes
FACE_SWITCH = 3.0  # switch faces early only when another has this much more way to go
PUSH_GAP = 0.04  # m between co-pushers side by side
CONTACT_TOL = 0.06  # m: a pusher this close to its box (or to the pusher ahead) is in contact
REPLAN_SHIFT = 0.5  # m: re-plan an approach when its target moved this much
ARRIVED = 1.0  # m behind the face: a pusher this close is at the box
SHIFTS = (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3, 0.45, -0.45)  # m, tried to fit a row of slots
# A box pushed into another box (or a robot) stops though its pushers are strong enough; after
# SIDESTEP_AFTER s without moving STUCK_STEP, its pushers push it across its way for
# SIDESTEP_TIME s (at least SIDESTEP_WAY m), then go on: round the obstacle, not into it.
SIDESTEP_AFTER = 3.0
SIDESTEP_PARTIAL_AFTER = 15.0  # s: the same when only some of them reach the box
SIDESTEP_TIME = 6.0
SIDESTEP_WAY = 1.0
STUCK_STEP = 0.05
BOX_MARGIN = 0.1  # m kept between a pushed box and the other boxes in its way
WALL_KEEP = 2.0  # pusher radii (plus 0.1 m) kept between a box and a wall its goal is not at

Follow = Callable[[RobotBody, Point, float], tuple[float, float]]


class Pushing:
    def __init__(self, boxes: dict[str, BoxBody], planners: dict[float, Planner],
                 follow: Follow):
        self.boxes = boxes
        self.box_index = {bid: i for i, bid in enumerate(boxes)}
        self.planners = planners
        self.follow = follow  # the controller's path follower, for long approaches
        self.faces: dict[str, int] = {}  # box -> face its pushers press on (see _face)
        self.plans: dict[str, tuple] = {}  # box -> this tick's plan (see _plan)
        # box -> x, y, t it last moved, its pushers then, since when they were strong enough
        self.moved: dict[str, tuple[float, float, float, int, float]] = {}
        # box -> (face it was stuck on, until when, face it is pushed across on: -1 not chosen)
        self.sidestep: dict[str, tuple[int, float, int]] = {}

    def begin_tick(self) -> None:
        self.plans = {}

    def _face(self, bx: BoxBody, row: list[float], goal: Point, radius: float,
              t: float = 0.0) -> tuple[float, ...]:
        """The face the pushers of `bx` press on, chosen once per tick for all of them.

        A box is pushed square on one face, along that face's inward normal (pushing a corner
        or a slanted face makes the pushers slide off and the box spin), so it travels to its
        goal in a staircase: along one box axis, then the other. Only faces the pushers can get
        behind count (not against a wall or an obstacle), the way along a face stops at the
        walls, and the face in use is kept until its way is used up (or another has far more
        to go), so pushers walk round the box as seldom as possible. Returns (dx, dy) the push direction, h the box's half extent along it, w
        across it, and the way left along it.
        """
        bpx, bpy, _, _, ang = row
        ca, sa = math.cos(ang), math.sin(ang)
        gx, gy = goal[0] - bpx, goal[1] - bpy
        comps = (gx * ca + gy * sa, -gx * sa + gy * ca)  # goal offset in the box frame
        hw, hh = bx.half
        faces = []  # (way left, k, dx, dy, h, w) for +x, +y, -x, -y
        for k in range(4):
            axis_x = k % 2 == 0
            sign = 1.0 if k < 2 else -1.0
            dx, dy = (ca * sign, sa * sign) if axis_x else (-sa * sign, ca * sign)
            h, w = (hw, hh) if axis_x else (hh, hw)
            way = min(sign * comps[k % 2], self._room(bpx, bpy, dx, dy, math.hypot(hw, hh),
                                                      WALL_KEEP * radius + 0.1, goal))
            faces.append((way, k, dx, dy, h, w))
        usable = [f for f in faces if self._reachable(bpx, bpy, f, radius)]
        side = self.sidestep.get(bx.id)
        if side is not None and t < side[1]:
            across = [f for f in usable if f[1] % 2 != side[0] % 2]
            if side[2] < 0 and across:  # one side, kept for the whole sidestep: towards the
                pick = max(across, key=lambda f: (f[0] > PUSH_DONE,  # goal, else the roomier
                                                  self._room(bpx, bpy, f[2], f[3], hw + hh)))
                side = self.sidestep[bx.id] = (side[0], side[1], pick[1])
            chosen = [f for f in across if f[1] == side[2]]
            if chosen:
                way, k, dx, dy, h, w = chosen[0]
                self.faces[bx.id] = k
                return dx, dy, h, w, max(way, SIDESTEP_WAY)
        # Faces whose way is open (no other box in it for PUSH_DONE at least) go first, ranked
        # by how far they can go unobstructed: a box pushed along the axis with more way to go
        # ran into another box lying there and was stuck for 60 s (3 pushers, 30 robots).
        opened = [(e, *f[1:]) for f in usable
                  if (e := min(f[0], self._clear(bx, bpx, bpy, f[2], f[3]))) >= PUSH_DONE]
        pool = opened or usable or faces
        best = max(pool)
        cur = next((f for f in pool if f[1] == self.faces.get(bx.id, best[1])), best)
        if best is not cur and (best[0] > FACE_SWITCH * cur[0] or cur[0] < PUSH_DONE):
            cur = best
        self.faces[bx.id] = cur[1]
        _, k, dx, dy, h, w = cur
        return dx, dy, h, w, faces[k][0]  # (the way left to the goal: ease-in, and done)

    def _watch(self, bx: BoxBody, row: list[float], group: list[RobotBody], t: float) -> None:
        """Notice a box its pushers press on that has not moved (see SIDESTEP_AFTER)."""
        last = self.moved.get(bx.id)
        force = sum(rb.force for rb in group if rb.pushing)
        whole = sum(rb.force for rb in group)
        ff = bx.friction_force
        if last is None or math.hypot(row[0] - last[0], row[1] - last[1]) > STUCK_STEP \
                or force <= 0.0 or whole <= ff or len(group) != last[3]:
            # (too heavy for them is no obstacle; a newcomer needs its time to get there)
            last = (row[0], row[1], t, len(group), math.inf)
        # The pushers' time counts from when they were first strong enough at the box, and a
        # moment out of contact does not restart it: a pusher that kept losing its slot and
        # finding it again reset this watch for 60 s, and the box never sidestepped.
        strong = min(last[4], t) if force > ff else last[4]
        self.moved[bx.id] = (*last[:4], strong)
        if bx.id in self.faces and (t - strong > SIDESTEP_AFTER
                                    or t - last[2] > SIDESTEP_PARTIAL_AFTER):
            # Strong enough but stopped, or strong enough together while some cannot reach
            # their slots (the box wedged against others at a crowded zone's edge).
            self.sidestep[bx.id] = (self.faces[bx.id], t + SIDESTEP_TIME, -1)
            self.moved[bx.id] = (row[0], row[1], t + SIDESTEP_TIME, len(group), math.inf)

    def _plan(self, bx: BoxBody, row: list[float], group: list[RobotBody],
              t: float = 0.0) -> tuple:
        """Face and slots of one box's pushers, once per tick (cached until the next tick).

        Slots go by where the pushers are: the ones nearest the face fill the first row, each
        row is ordered across the face, so two pushers never have to swap places to get to
        their slots.
        """
        r = max(rb.radius for rb in group)
        self._watch(bx, row, group, t)
        face = self._face(bx, row, group[0].goal, r, t)
        ux, uy, h, w, _ = face
        spacing = 2.0 * r + PUSH_GAP
        # Centres may sit a little past the face edges (half a radius): still a square push.
        per_row = int((2.0 * w + r) / spacing) + 1
        nx, ny = -uy, ux
        rel = [((rb.last_pos[0] - row[0]) * ux + (rb.last_pos[1] - row[1]) * uy,
                (rb.last_pos[0] - row[0]) * nx + (rb.last_pos[1] - row[1]) * ny, rb.id)
               for rb in group]
        rel.sort(key=lambda a: (-a[0], a[2]))  # nearest the face first
        slots: dict[str, tuple[float, float]] = {}  # robot -> (lateral offset, back distance)
        # The first row is centred on the pushers already there, so the first to arrive
        # pushes the middle of the face, not a corner (a lone off-centre pusher would only
        # spin a box it cannot move).
        here = sum(1 for a in rel if -(h + r + ARRIVED) < a[0] < 0.0 and abs(a[1]) < w + r + ARRIVED)
        first = min(per_row, max(1, here) if here < len(group) else len(group))
        laterals = [(c - (first - 1) / 2.0) * spacing for c in range(first)]
        laterals = self._fit(row, ux, uy, h + r + 0.02, laterals, w + 0.5 * r, r)
        for k in range(0, len(rel), first):  # rows of `first`; latecomers queue behind
            back = h + r + 0.02 + (k // first) * spacing
            for rid, lateral in _columns(rel[k:k + first], laterals).items():
                slots[rid] = (lateral, back)
        return face, spacing, slots

    def _clear(self, bx: BoxBody, x: float, y: float, dx: float, dy: float) -> float:
        """How far box `bx` at (x, y) can travel along (dx, dy) before it comes within
        BOX_MARGIN of another box (bounding circles)."""
        e = math.hypot(*bx.half)
        room = math.inf
        for other in self.boxes.values():
            if other is bx:
                continue
            o = other.body.position
            vx, vy = o.x - x, o.y - y
            along = vx * dx + vy * dy
            if along <= 0.0:
                continue
            reach = e + math.hypot(*other.half) + BOX_MARGIN
            perp = abs(vx * dy - vy * dx)
            if perp < reach:
                room = min(room, max(0.0, along - math.sqrt(reach * reach - perp * perp)))
        return room

    def _room(self, x: float, y: float, dx: float, dy: float, extent: float,
              keep: float = 0.0, goal: Point | None = None) -> float:
        """How far the box can travel along (dx, dy) before it meets a wall (a rotated box
        pushed along its own axis may head for a wall short of the goal's projection).

        With `keep`, a box not yet that close to a wall (beyond its extent) stops `keep` away
        from it, unless its goal lies that close: between the box and a wall nearer than a
        pusher's width nobody can get behind that side, so it could never be pushed away from
        the wall again. A box pushed on a face turned 15 degrees drifted into the wall it ran
        along and stayed there for good (box-t4, 30 robots: 500 s, four coalitions)."""
        planner = next(iter(self.planners.values()))
        room = math.inf
        for i, (p, d, hi) in enumerate(((x, dx, planner.width), (y, dy, planner.height))):
            g = None if goal is None else goal[i]
            if d > 1e-9:
                far = extent + keep if keep > 0.0 and p <= hi - extent - keep \
                    and (g is None or g <= hi - extent - keep) else extent
                room = min(room, (hi - far - p) / d)
            elif d < -1e-9:
                near = extent + keep if keep > 0.0 and p >= extent + keep \
                    and (g is None or g >= extent + keep) else extent
                room = min(room, (near - p) / d)
        return max(room, 0.0)

    def _reachable(self, bpx: float, bpy: float, f: tuple, radius: float) -> bool:
        """Can a pusher get behind face `f` (somewhere along it, not in a wall or obstacle)?"""
        _, _, dx, dy, h, w = f
        planner = self.planners[radius]
        cx, cy = bpx - dx * (h + radius + 0.02), bpy - dy * (h + radius + 0.02)
        limit = w + 0.5 * radius
        return any(planner.fits((cx - dy * sh, cy + dx * sh)) for sh in SHIFTS if abs(sh) <= limit)

    def _fit(self, row: list[float], ux: float, uy: float, back: float, laterals: list[float],
             limit: float, r: float) -> list[float]:
        """Shift the first row sideways (within `limit` of the face centre) until every slot
        is reachable, e.g. a box pushed along a wall: no slot inside the wall."""
        planner = self.planners[r]
        nx, ny = -uy, ux
        bx, by = row[0] - ux * back, row[1] - uy * back
        for shift in SHIFTS:
            moved = [lat + shift for lat in laterals]
            if abs(moved[0]) > limit or abs(moved[-1]) > limit:
                continue
            if all(planner.fits((bx + nx * lat, by + ny * lat)) for lat in moved):
                return moved
        return laterals

    def velocity(self, rb: RobotBody, p: Point, boxes: list[list[float]],
                 group: list[RobotBody], t: float) -> tuple[float, float]:
        """Motor target of pusher `rb` at `p`; group: every pusher of its box this tick."""
        bx = self.boxes[rb.box]
        row_ = boxes[self.box_index[rb.box]]
        plan = self.plans.get(bx.id)
        if plan is None:
            plan = self.plans[bx.id] = self._plan(bx, row_, group, t)
        (ux, uy, h, w, way), spacing, slots = plan
        bpx, bpy, ang = row_[0], row_[1], row_[4]
        if way < PUSH_DONE:
            rb.pushing = False
            return (0.0, 0.0)
        nx, ny = -uy, ux
        r = rb.radius
        lateral, back = slots[rb.id]
        ax, ay = bpx - ux * back + nx * lateral, bpy - uy * back + ny * lateral
        rx, ry = p[0] - bpx, p[1] - bpy
        along, lat = rx * ux + ry * uy, rx * nx + ry * ny
        vmax = rb.speed
        if rb.push_phase == 1:
            slipped = abs(lat - lateral) > spacing * 0.9 or along > -(h + 0.3 * r)
            lost = along < -(back + 0.5)
            if slipped or lost:
                rb.push_phase = 0
        if rb.push_phase == 0:
            rb.pushing = False
            if math.hypot(p[0] - ax, p[1] - ay) < 0.12:
                rb.push_phase = 1
            else:
                return self._approach(rb, p, (bpx, bpy), (ux, uy), (nx, ny), h, w, lat, along,
                                      (ax, ay), t)
        gap = box_gap(p, (bpx, bpy), math.cos(ang), math.sin(ang), bx.half) - r
        rb.pushing = gap <= CONTACT_TOL + back - (h + r + 0.02)
        s = vmax * PUSH_SPEED * min(1.0, max(0.15, way / 0.8))  # ease in: no overshoot
        c = max(-0.5, min(0.5, 2.0 * (lateral - lat))) * vmax
        return (ux * s + nx * c, uy * s + ny * c)

    def _approach(self, rb: RobotBody, p: Point, bp: Point, u: Point, n: Point, h: float,
                  w: float, lat: float, along: float, a: Point, t: float) -> tuple[float, float]:
        """Get behind the box: around its side if the robot is beside or in front of it."""
        r = rb.radius
        side = -1.0 if lat < 0.0 else 1.0
        clear = w + r + 0.3
        if along > 0.0 and abs(lat) < clear:
            target = (bp[0] + n[0] * side * clear, bp[1] + n[1] * side * clear)
        elif along > -(h + r):
            back = h + r + 0.2
            target = (bp[0] + n[0] * side * clear - u[0] * back,
                      bp[1] + n[1] * side * clear - u[1] * back)
        else:
            target = a
        far = math.hypot(target[0] - p[0], target[1] - p[1])
        if far > 1.5:
            # Long way: plan around static obstacles; re-plan when the target has moved.
            if rb.path_goal is None or math.hypot(target[0] - rb.path_goal[0],
                                                  target[1] - rb.path_goal[1]) > REPLAN_SHIFT:
                rb.path = self.planners[r].path(p, target)
                rb.path_goal = target
            rb.tol = 0.1
            if rb.path:
                v = self.follow(rb, p, t)
                rb.arrived = False
                return v
        rb.path, rb.path_goal = [], None
        s = min(rb.speed, ARRIVE_GAIN * far + 0.1)
        if far <= 1e-9:
            return (0.0, 0.0)
        return ((target[0] - p[0]) / far * s, (target[1] - p[1]) / far * s)


def box_gap(p: Point, centre: Point, ca: float, sa: float, half: Point) -> float:
    """Distance from point p to a box (centre, rotation cos/sin, half extents); 0 inside."""
    dx, dy = p[0] - centre[0], p[1] - centre[1]
    lx, ly = abs(dx * ca + dy * sa) - half[0], abs(-dx * sa + dy * ca) - half[1]
    return math.hypot(max(lx, 0.0), max(ly, 0.0))


def _columns(members: list[tuple[float, float, str]], laterals: list[float]) -> dict[str, float]:
    """Columns (lateral offsets) for one row of pushers, given as (along, lateral, id).

    A full row is ordered across the face, so no two have to swap places. A short row (the
    last, behind the others) takes the columns nearest its pushers: a lone pusher of the second
    row sent to the first column while it stood behind the second never pushed the one ahead,
    and two of three scouts' 15 N could not move a 36 N box (box-t90, 50 robots)."""
    row = sorted(members, key=lambda a: (a[1], a[2]))
    if len(row) >= len(laterals):
        return {rid: lat for (_, _, rid), lat in zip(row, laterals)}
    free = list(laterals)
    out: dict[str, float] = {}
    for _, lat, rid in row:  # across the face, each to the nearest column still free
        pick = min(free, key=lambda c: (abs(c - lat), c))
        free.remove(pick)
        out[rid] = pick
    return out

"""What each task type means physically: done, being worked on, progress, blocked, interrupted.

One small tracker per task, read at the task rate by `world.tasks.TaskBook`. Robots count as
working on a task when their last command named it (`Command.task`). Conventions:
- push: done when the box lies in the target zone (its centre at least half its size inside)
  and its pushers are done with it: at their goal point (within SETTLE_NEAR on both axes),
  none left on it, or no 5 cm nearer that point for SETTLE_TIME (the point taken, or a light
  box that rolls about it); or when its centre lies in the zone and, pushed, it got no 5 cm
  nearer for EDGE_SETTLE_TIME (the zone's objects bar its way in). Boxes left at the
  zone's edge as soon as their centre crossed it walled the next box's pushers off from its far
  face, and the next box off from the zone; `blocked` when its pushers have
  been in contact for BLOCK_TIME without the box moving BLOCK_MOVE, with the world's estimate of
  pushers needed, floor(mass*g*friction / mean pusher force) + 1;
- carry: done when the item has been picked up and lies, released, inside the zone;
- inspect: done when every point has been visited (centre within VISIT_RADIUS, for the task's
  `duration` seconds per point) by a robot that fills one of the task's roles;
- dwell: time accumulates while the task's roles are all filled by robots with a dwell command
  for it, within the presence radius of its location (anywhere for zero-travel missions); done
  when the accumulated time reaches the (scaled) duration; losing presence interrupts it;
- recharge: done when reqno robots docked at its charger for it are full;
- board: done when a robot working on it rides a carrier inside the target zone (or at once
  when the task names no zone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from missions.model import Mission, Rect, Task

from .bodies import DWELL, PUSH, RobotBody
from .geometry import rect_distance
from .space import Bodies

BLOCK_TIME = 2.0  # s of pushing without the box moving
BLOCK_MOVE = 0.05  # m
VISIT_RADIUS = 0.5  # m: a camera sees a point from this close (its centre within)


def presence_radius(reqno: int) -> float:
    """Radius around a dwell location within which robots count as present (room for reqno)."""
    return 0.75 + 0.5 * math.sqrt(max(1, reqno))


@dataclass(slots=True)
class Reading:
    working: bool = False  # someone is physically working on it right now
    done: bool = False  # the completion condition holds
    progress: float = 0.0
    remaining: float = 0.0
    blocked: int = 0  # > 0: pushers stalled; robots the world estimates are needed
    lost: bool = False  # required presence lost after it was there
    detail: str = ""


def fills_roles(task: Task, robots: list[RobotBody]) -> bool:
    """Can `robots` fill every role of `task`, one role slot per robot? (bipartite matching)"""
    slots = [role.caps for role in task.roles for _ in range(role.count)]
    if len(robots) < len(slots):
        return False
    match: dict[int, int] = {}  # slot -> robot index (Kuhn's augmenting paths)

    def assign(s: int, seen: set[int]) -> bool:
        for i, rb in enumerate(robots):
            if i in seen or not rb.has_all(slots[s]):
                continue
            seen.add(i)
            owner = next((k for k, v in match.items() if v == i), None)
            if owner is None or assign(owner, seen):
                match[s] = i
                return True
        return False

    return all(assign(s, set()) for s in range(len(slots)))


def fills_a_role(task: Task, rb: RobotBody) -> bool:
    return not task.roles or any(rb.has_all(role.caps) for role in task.roles)


class _Tracker:
    def __init__(self, task: Task, mission: Mission, bodies: Bodies, scale: float):
        self.task, self.mission, self.bodies, self.scale = task, mission, bodies, scale

    def zone(self) -> Rect | None:
        return self.mission.arena.zone(self.task.target).rect if self.task.target else None

    def read(self, t: float, dt: float, workers: list[RobotBody]) -> Reading:
        raise NotImplementedError


def inner(r: Rect, margin: float) -> Rect:
    """`r` shrunk by `margin` on every side, but never below a tenth of its size."""
    mx = min(margin, 0.45 * (r.xmax - r.xmin))
    my = min(margin, 0.45 * (r.ymax - r.ymin))
    return Rect(r.xmin + mx, r.ymin + my, r.xmax - mx, r.ymax - my)


SETTLE_NEAR = 0.15  # m: a box this close to its pushers' goal point (both axes) is there
# m: a box overhanging its zone's edge by this much still lies in it (pressed against what
# holds it at the edge, it jittered a few millimetres in and out, and every exit restarted
# its settling time: 3 scouts pushed box-t7 there for 130 s)
ZONE_SLACK = 0.05
SETTLE_TIME = 5.0  # s: a box in its zone that got no BLOCK_MOVE nearer its goal this long stays
# s: the same for a box whose centre is in its zone but short of the inner rectangle, while
# it is pushed: the objects the zone holds bar its way in (box-t17, 10 robots: 0.19 m short of
# the inner rectangle of a small zone holding five objects, pushed by six lone pushers in
# turn for 630 s, and the run stalled). Long enough that a box on its way in is not left at
# the edge, where it would wall the next box off.
EDGE_SETTLE_TIME = 20.0


class PushTracker(_Tracker):
    def __init__(self, *a):
        super().__init__(*a)
        self.box = self.bodies.boxes[self.task.object]
        self.outer = self.zone()
        self.rect = inner(self.outer, max(self.mission.box(self.task.object).size) / 2.0)
        p = self.box.body.position
        self.d0 = max(rect_distance(self.rect, p.x, p.y), 1e-6)
        self.anchor = (p.x, p.y)
        self.anchor_t: float | None = None
        self.nearest = (math.inf, 0.0)  # in its zone: its best distance to the goal, and when

    def read(self, t, dt, workers):
        p = self.box.body.position
        rem = rect_distance(self.rect, p.x, p.y)
        pushers = [rb for rb in workers if rb.pushing and rb.box == self.box.id]
        r = Reading(working=bool(pushers), done=self._settled(p, t, workers),
                    progress=1.0 - rem / self.d0, remaining=rem)
        if not pushers:
            self.anchor_t = None
        elif (self.anchor_t is None
              or math.hypot(p.x - self.anchor[0], p.y - self.anchor[1]) > BLOCK_MOVE):
            self.anchor, self.anchor_t = (p.x, p.y), t
        elif t - self.anchor_t >= BLOCK_TIME:
            force = sum(rb.force for rb in pushers) / len(pushers)
            ff = self.box.friction_force
            r.blocked = min(1000, int(ff // max(force, 1e-9)) + 1)
            r.detail = (f"{self.box.id} does not move: ground friction {ff:.1f} N, "
                        f"{len(pushers)} pusher(s) of {force:.1f} N")
        return r

    def _settled(self, p, t: float, workers: list[RobotBody]) -> bool:
        edge = rect_distance(self.rect, p.x, p.y) > ZONE_SLACK
        if edge and not self.outer.contains(p.x, p.y):
            self.nearest = (math.inf, t)
            return False
        goals = [rb.goal for rb in workers if rb.mode == PUSH and rb.box == self.box.id]
        if not goals:
            if edge:
                self.nearest = (math.inf, t)
            return not edge
        if any(abs(p.x - g[0]) <= SETTLE_NEAR and abs(p.y - g[1]) <= SETTLE_NEAR for g in goals):
            return True
        d = min(math.hypot(p.x - g[0], p.y - g[1]) for g in goals)
        if d < self.nearest[0] - BLOCK_MOVE:
            self.nearest = (d, t)
        return t - self.nearest[1] >= (EDGE_SETTLE_TIME if edge else SETTLE_TIME)


class CarryTracker(_Tracker):
    def __init__(self, *a):
        super().__init__(*a)
        self.item = self.bodies.items[self.task.object]
        self.rect = self.zone()
        p = self.item.body.position
        self.d0 = max(rect_distance(self.rect, p.x, p.y), 1e-6)

    def read(self, t, dt, workers):
        it = self.item
        p = it.body.position
        rem = rect_distance(self.rect, p.x, p.y)
        done = it.picked and not it.held_by and self.rect.contains(p.x, p.y)
        return Reading(working=bool(it.held_by), done=done, remaining=rem,
                       progress=0.5 * it.picked + 0.5 * (1.0 - rem / self.d0))


class InspectTracker(_Tracker):
    def __init__(self, *a):
        super().__init__(*a)
        pts = self.task.points or ((self.mission.task_start(self.task),))
        self.points = list(pts)
        self.seen = [False] * len(self.points)
        self.spent = [0.0] * len(self.points)

    def read(self, t, dt, workers):
        need = self.task.duration
        for rb in workers:
            if rb.stopped or not fills_a_role(self.task, rb):
                continue
            x, y = rb.last_pos
            for k, (px, py) in enumerate(self.points):
                if not self.seen[k] and math.hypot(x - px, y - py) <= VISIT_RADIUS:
                    self.spent[k] += dt
                    self.seen[k] = self.spent[k] >= need
        n, seen = len(self.points), sum(self.seen)
        return Reading(working=seen > 0 or any(self.spent), done=seen == n,
                       progress=seen / n, remaining=float(n - seen))


class DwellTracker(_Tracker):
    def __init__(self, *a):
        super().__init__(*a)
        self.where = self.task.location or self.mission.task_start(self.task)
        self.radius = presence_radius(self.task.reqno)
        self.need = self.task.duration * self.scale
        self.served = 0.0
        self.was_filled = False

    def read(self, t, dt, workers):
        zt = self.mission.zero_travel
        wx, wy = self.where
        here = [rb for rb in workers if rb.mode == DWELL and not rb.stopped and
                (zt or math.hypot(rb.last_pos[0] - wx, rb.last_pos[1] - wy) <= self.radius)]
        filled = fills_roles(self.task, here)
        lost = self.was_filled and not filled
        if filled and self.was_filled:  # the whole interval since the last reading was served
            self.served += dt
        self.was_filled = filled
        left = max(0.0, self.need - self.served)
        return Reading(working=filled, done=filled and left <= 1e-9, remaining=left, lost=lost,
                       progress=1.0 if self.need <= 0 else self.served / self.need,
                       detail="required robots no longer present" if lost else "")


class RechargeTracker(_Tracker):
    def read(self, t, dt, workers):
        docked = [rb for rb in workers if rb.docked and rb.docked == self.task.target]
        if not docked:
            return Reading()
        caps = [rb.type.battery.capacity for rb in docked]
        full = sum(rb.battery >= c - 1e-6 for rb, c in zip(docked, caps))
        rate = [self.bodies.chargers[rb.docked].rate or rb.type.battery.charge for rb in docked]
        left = max((c - rb.battery) / max(q, 1e-9) for rb, c, q in zip(docked, caps, rate))
        frac = sum(rb.battery / c for rb, c in zip(docked, caps)) / len(docked)
        return Reading(working=True, done=full >= max(1, self.task.reqno), progress=frac,
                       remaining=max(0.0, left))


class BoardTracker(_Tracker):
    def __init__(self, *a):
        super().__init__(*a)
        self.rect = self.zone()
        self.d0: float | None = None

    def read(self, t, dt, workers):
        riders = [rb for rb in workers if rb.carrier]
        if not riders:
            return Reading()
        if self.rect is None:
            return Reading(working=True, done=True, progress=1.0)
        rem = min(rect_distance(self.rect, *rb.last_pos) for rb in riders)
        if self.d0 is None:
            self.d0 = max(rem, 1e-6)
        return Reading(working=True, done=rem <= 0.0, remaining=rem,
                       progress=0.5 + 0.5 * (1.0 - rem / self.d0))


_TRACKERS = {"push": PushTracker, "carry": CarryTracker, "inspect": InspectTracker,
             "dwell": DwellTracker, "recharge": RechargeTracker, "board": BoardTracker}


def tracker_for(task: Task, mission: Mission, bodies: Bodies, scale: float) -> _Tracker:
    return _TRACKERS[task.type](task, mission, bodies, scale)

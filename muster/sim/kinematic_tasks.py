"""What each task type means physically in the kinematic world of `muster sim`: one handler per
type, looked up in `TASK_KINDS` (as `world.task_physics` does for the pymunk world).

A handler holds no state (that is the task's `TaskPhys`); the world calls it when something
that may concern its task happened:
- dwell: work runs while robots with a dwell command for it, within 0.5 m of its location, fill
  its roles; an interruption keeps the work done so far; done when it reaches the (scaled)
  duration;
- push: pushers whose summed force beats the box's ground friction move it at the slowest
  one's push speed straight to the task's end; too weak, they are reported blocked after
  BLOCK_AFTER s, with the pushers the strongest able type would need;
- recharge: the first (by id) of the robots docked for it charges to full at the charger's
  rate (or its own);
- inspect: a robot with an inspect command sees the points within 0.3 m of where it stopped,
  once it stayed there the task's duration;
- carry: starts when its item is gripped, done when it is released inside the target zone;
- board: done when its rider alights inside the target zone.
"""

from __future__ import annotations

import math
from typing import Protocol

from agent.classify import can_fill
from missions.model import Mission, Point, distance
from missions.timing import push_speed_factor, push_way
from protocol.messages import TaskEvent

from .kinematic_state import SimBody, TaskPhys

GRAVITY = 9.81
BLOCK_AFTER = 2.0  # s of pushing without motion before the world reports the push blocked
DWELL_NEAR = 0.5  # m: a dwelling robot this close to the task's location is present
VISIT_NEAR = 0.3  # m: an inspecting robot this close to a point sees it

DONE, BLOCKED, VISIT = "done", "blocked", "visit"  # the timers the handlers set


class World(Protocol):
    """What a handler reads and changes of the kinematic world."""

    m: Mission
    now: float
    bodies: dict[str, SimBody]
    boxes: dict[str, Point]
    moved: set[str]
    events: list[TaskEvent]

    def at(self, t: float, kind: str, ident: str, token: int) -> None: ...

    def start(self, tp: TaskPhys, robots: tuple[str, ...]) -> None: ...

    def achieve(self, tp: TaskPhys) -> None: ...

    def update(self, body: SimBody) -> None: ...

    def drive(self, body: SimBody, d: float) -> None: ...


class TaskKind:
    """A task type's physics; by default nothing the world does concerns it."""

    def workers(self, w: World, tp: TaskPhys) -> list[str]:
        """The robots working on the task now (standing, with a work command for it)."""
        out = []
        for b in w.bodies.values():
            if not b.alive or b.stopped or b.work != tp.task.id or b.moving:
                continue
            if b.kind not in ("dwell", "push", "dock"):
                continue
            if self.present(w, tp, b):
                out.append(b.robot)
        return sorted(out)

    def present(self, w: World, tp: TaskPhys, body: SimBody) -> bool:
        """Does a worker standing where `body` stands count?"""
        return True

    def remaining(self, tp: TaskPhys) -> float:
        """What a `started` event says is left."""
        return 0.0

    def presence_changed(self, w: World, tp: TaskPhys, workers: list[str]) -> None:
        """A robot started or stopped working on the task; `workers` are those on it now."""

    def work_done(self, w: World, tp: TaskPhys) -> None:
        """The DONE timer the handler set (for the task's current token) is due."""

    def blocked_due(self, w: World, tp: TaskPhys) -> None:
        """The BLOCKED timer the handler set (for the task's current token) is due."""

    def arrived(self, w: World, tp: TaskPhys, body: SimBody) -> None:
        """`body`, inspecting for the task, reached the point it was sent to."""

    def visit_due(self, w: World, tp: TaskPhys, body: SimBody) -> None:
        """The VISIT timer set for `body` (for its current command) is due."""

    def gripped(self, w: World, tp: TaskPhys, body: SimBody, item: str) -> None:
        """`body` picked `item` up."""

    def released(self, w: World, tp: TaskPhys, body: SimBody, item: str) -> None:
        """`body` let go of `item` where it stands."""

    def alighted(self, w: World, tp: TaskPhys, body: SimBody) -> None:
        """`body`, working on the task, got off its carrier where it stands."""


class Dwell(TaskKind):
    def present(self, w, tp, body):
        return w.m.zero_travel or distance(body.pos, w.m.task_start(tp.task)) <= DWELL_NEAR

    def presence_changed(self, w, tp, workers):
        t = tp.task
        running = bool(workers) and can_fill(w.m, t, workers)
        if running and tp.running_since < 0:
            tp.running_since = w.now
            tp.token += 1
            left = max(0.0, t.duration * tp.scale - tp.done_work)
            w.at(w.now + left, DONE, t.id, tp.token)
            w.start(tp, tuple(workers))
        elif not running and tp.running_since >= 0:
            self._accumulate(w, tp)
            tp.token += 1
            w.events.append(TaskEvent(task=t.id, state="interrupted",
                                      progress=self._progress(tp), robots=tuple(workers)))

    def work_done(self, w, tp):
        self._accumulate(w, tp)
        w.achieve(tp)

    def _accumulate(self, w: World, tp: TaskPhys) -> None:
        spent = w.now - tp.running_since
        tp.done_work += spent
        tp.running_since = -1.0
        for r in tp.robots:
            b = w.bodies[r]
            if b.alive:
                b.battery = max(0.0, b.battery - w.m.robot_type(r).battery.work * spent)

    def _progress(self, tp: TaskPhys) -> float:
        total = tp.task.duration * tp.scale
        return 1.0 if total <= 0 else min(1.0, tp.done_work / total)


class Push(TaskKind):
    def presence_changed(self, w, tp, workers):
        t = tp.task
        box = w.m.box(t.object)
        friction = box.mass * GRAVITY * box.friction
        force = sum(w.m.robot_type(r).force for r in workers)
        tp.token += 1
        if tp.running_since >= 0:  # the box was moving: it stops where it is now
            w.boxes[t.object] = self._box_position(w, tp)
            w.moved.add(t.object)
            tp.running_since = -1.0
        if not workers:
            tp.blocked_since = -1.0
            return
        if force + 1e-9 < friction:
            if tp.blocked_since < 0:
                tp.blocked_since = w.now
                w.at(w.now + BLOCK_AFTER, BLOCKED, t.id, tp.token)
            return
        tp.blocked_since = -1.0
        goal = w.m.task_end(t)
        speed = min(w.m.robot_type(r).speed for r in workers) * push_speed_factor(len(workers))
        d = 0.0 if w.m.zero_travel else push_way(w.boxes[t.object], goal)
        tp.running_since = w.now
        tp.robots = tuple(workers)
        tp.done_work = d / max(speed, 1e-6) * tp.scale  # seconds until the box arrives
        w.at(w.now + tp.done_work, DONE, t.id, tp.token)
        w.start(tp, tuple(workers))

    def _box_position(self, w: World, tp: TaskPhys) -> Point:
        start = w.boxes[tp.task.object]
        goal = w.m.task_end(tp.task)
        if tp.done_work <= 0:
            return goal
        f = min(1.0, (w.now - tp.running_since) / tp.done_work)
        return (start[0] + (goal[0] - start[0]) * f, start[1] + (goal[1] - start[1]) * f)

    def work_done(self, w, tp):  # the box arrived
        goal = w.m.task_end(tp.task)
        w.boxes[tp.task.object] = goal
        w.moved.add(tp.task.object)
        for r in tp.robots:
            b = w.bodies[r]
            if b.alive:
                w.drive(b, distance(b.pos, goal))
                b.pos = goal
                w.update(b)
        tp.running_since = -1.0
        w.achieve(tp)

    def blocked_due(self, w, tp):
        if tp.blocked_since < 0:
            return
        t = tp.task
        box = w.m.box(t.object)
        friction = box.mass * GRAVITY * box.friction
        forces = sorted((rt.force for rt in w.m.robot_types.values()
                         if rt.has_all(t.reqcap)), reverse=True) or [1.0]
        need = max(1, math.ceil(friction / max(forces[0], 1e-6)))
        w.events.append(TaskEvent(task=t.id, state="blocked", progress=0.0,
                                  robots=tuple(self.workers(w, tp)), reqno=min(need, 1000),
                                  detail="box does not move"))


class Recharge(TaskKind):
    def presence_changed(self, w, tp, workers):
        if not workers or tp.running_since >= 0:
            return
        r = workers[0]
        b = w.bodies[r]
        rt = w.m.robot_type(r)
        charger = w.m.arena.charger(tp.task.target) if tp.task.target else None
        rate = (charger.rate if charger and charger.rate > 0 else rt.battery.charge)
        tp.running_since = w.now
        tp.robots = (r,)
        tp.token += 1
        w.at(w.now + (rt.battery.capacity - b.battery) / max(rate, 1e-6), DONE,
             tp.task.id, tp.token)
        w.start(tp, (r,))

    def work_done(self, w, tp):  # full
        for r in tp.robots:
            b = w.bodies[r]
            b.battery = w.m.robot_type(r).battery.capacity
            w.update(b)
        w.achieve(tp)


class Inspect(TaskKind):
    def remaining(self, tp):
        return float(len(tp.task.points) - len(tp.visited))

    def arrived(self, w, tp, body):
        # As the world does: a point counts once the robot stayed there its duration.
        w.start(tp, (body.robot,))
        w.at(w.now + tp.task.duration * tp.scale, VISIT, body.robot, body.token)

    def visit_due(self, w, tp, body):
        task = tp.task
        if not w.m.robot_type(body.robot).has_all(task.reqcap):
            return
        for i, p in enumerate(task.points):
            if distance(p, body.pos) <= VISIT_NEAR or w.m.zero_travel:
                tp.visited.add(i)
        tp.robots = (body.robot,)
        w.start(tp, (body.robot,))
        if len(tp.visited) == len(task.points):
            w.achieve(tp)
        else:
            left = len(task.points) - len(tp.visited)
            w.events.append(TaskEvent(task=task.id, state="progress",
                                      progress=len(tp.visited) / len(task.points),
                                      remaining=float(left), robots=(body.robot,)))


class Carry(TaskKind):
    """Its robot is the one holding the item. Let go of outside the zone, the carry has nobody
    on it, which the world reports as it does any change of the robots on a task (a carrier
    that gave up left it believed carried for ever, and nobody took it again)."""

    def gripped(self, w, tp, body, item):
        if tp.task.object != item:
            return
        if tp.started and not tp.robots:
            tp.robots = (body.robot,)
            self._report(w, tp, 0.5)
        w.start(tp, (body.robot,))

    def released(self, w, tp, body, item):
        t = tp.task
        if t.object == item and not tp.achieved:
            if w.m.zero_travel or w.m.arena.zone(t.target).rect.contains(*body.pos):
                w.achieve(tp)
            elif tp.robots:
                tp.robots = ()
                self._report(w, tp, 0.5)

    @staticmethod
    def _report(w, tp, progress: float) -> None:
        w.events.append(TaskEvent(task=tp.task.id, state="progress", progress=progress,
                                  robots=tp.robots))


class Board(TaskKind):
    def alighted(self, w, tp, body):
        if w.m.zero_travel or w.m.arena.zone(tp.task.target).rect.contains(*body.pos):
            w.achieve(tp)


TASK_KINDS: dict[str, TaskKind] = {"dwell": Dwell(), "push": Push(), "recharge": Recharge(),
                                   "inspect": Inspect(), "carry": Carry(), "board": Board()}

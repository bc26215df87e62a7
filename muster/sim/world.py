"""The kinematic world of `muster sim`: straight-line motion, dwell timers, simple task physics.

Event-driven rather than stepped: a motion or a work period ends at a computed time, so a run
costs per event, not per tick. It plays the world's role on the in-memory bus: it applies the
body commands the cores publish, decides when tasks are physically achieved, and reports task
events and body updates. The pymunk world (world/) is the faithful one; this one is for
thousands of fast, deterministic missions.

Actual durations may differ from the nominal ones (`duration_noise`): each task's work takes
nominal x a factor drawn once per task, which the robots never see in advance.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
from dataclasses import dataclass, field

from agent.classify import can_fill
from missions.timing import PUSH_SPEED_FACTOR, push_way
from agent.events import BodyUpdate
from missions.model import Mission, Point, Task, distance
from protocol.messages import Command, ObjectState, TaskEvent

GRAVITY = 9.81
REACH = 0.6  # m: grip/board distance
BLOCK_AFTER = 2.0  # s of pushing without motion before the world reports the push blocked


@dataclass
class SimBody:
    robot: str
    pos: Point
    battery: float
    speed: float
    alive: bool = True
    stopped: bool = False
    # motion: from `a` at t0 to `b` at t1 (pos is `a` until then)
    a: Point = (0.0, 0.0)
    b: Point = (0.0, 0.0)
    t0: float = 0.0
    t1: float = -1.0
    work: str = ""  # task the body works on ("" none)
    kind: str = ""  # last command kind
    carrying: str = ""
    carrier: str = ""
    docked: str = ""
    token: int = 0  # invalidates scheduled completions of an older command

    def position(self, now: float) -> Point:
        if self.t1 <= self.t0 or now >= self.t1:
            return self.b if self.t1 >= 0 else self.pos
        f = (now - self.t0) / (self.t1 - self.t0)
        return (self.a[0] + (self.b[0] - self.a[0]) * f, self.a[1] + (self.b[1] - self.a[1]) * f)

    @property
    def moving(self) -> bool:
        return self.t1 >= 0


@dataclass
class TaskPhys:
    task: Task
    scale: float = 1.0  # actual / nominal duration
    achieved: bool = False
    started: bool = False
    running_since: float = -1.0
    done_work: float = 0.0  # seconds of work accumulated (dwell)
    token: int = 0
    visited: set[int] = field(default_factory=set)  # inspect points seen
    blocked_since: float = -1.0
    blocked_reported: bool = False
    robots: tuple[str, ...] = ()


class SimWorld:
    def __init__(self, mission: Mission, *, seed: int = 0, duration_noise: float = 0.0):
        self.m = mission
        rng = random.Random(seed)
        self.bodies: dict[str, SimBody] = {}
        for r in mission.robots:
            rt = mission.robot_types[r.type]
            self.bodies[r.id] = SimBody(r.id, (r.pose[0], r.pose[1]), rt.battery.capacity, rt.speed)
        self.items: dict[str, Point] = {i.id: i.pos for i in mission.items}
        self.holder: dict[str, str] = {}
        self.boxes: dict[str, Point] = {b.id: b.pos for b in mission.boxes}
        self.tasks: dict[str, TaskPhys] = {}
        for t in mission.tasks:
            scale = 1.0
            if duration_noise > 0:
                scale = max(0.05, 1.0 + rng.uniform(-duration_noise, duration_noise))
            self.tasks[t.id] = TaskPhys(t, scale)
        self.now = 0.0
        self._timers: list[tuple[float, int, str, str, int]] = []  # (t, seq, kind, id, token)
        self._seq = itertools.count()
        self.events: list[TaskEvent] = []
        self.updates: dict[str, BodyUpdate] = {}
        self.moved: set[str] = set()  # objects whose position changed since the last drain
        self.distance: dict[str, float] = {r: 0.0 for r in self.bodies}

    # ------------------------------------------------------------------ clock
    def next_time(self) -> float | None:
        return self._timers[0][0] if self._timers else None

    def advance(self, t: float) -> None:
        while self._timers and self._timers[0][0] <= t + 1e-12:
            at, _, kind, ident, token = heapq.heappop(self._timers)
            self.now = max(self.now, at)
            if kind == "arrive":
                self._arrive(ident, token)
            elif kind == "done":
                self._work_done(ident, token)
            elif kind == "blocked":
                self._check_blocked(ident, token)
            elif kind == "visit":
                self._visit_due(ident, token)
        self.now = max(self.now, t)

    def _at(self, t: float, kind: str, ident: str, token: int) -> None:
        heapq.heappush(self._timers, (t, next(self._seq), kind, ident, token))

    def drain(self) -> tuple[list[TaskEvent], list[tuple[str, BodyUpdate]]]:
        ev, up = self.events, list(self.updates.items())
        self.events, self.updates = [], {}
        return ev, up

    def drain_objects(self) -> list[ObjectState]:
        """Objects that moved since the last call, as the world would report them."""
        out = []
        for oid in sorted(self.moved):
            p = self.items.get(oid) if oid in self.items else self.boxes.get(oid)
            if p is not None:
                out.append(ObjectState(id=oid, x=p[0], y=p[1], held_by=self.holder.get(oid, "")))
        self.moved.clear()
        return out

    # ------------------------------------------------------------------ commands
    def apply(self, cmd: Command) -> None:
        body = self.bodies.get(cmd.robot)
        if body is None or not body.alive or body.stopped:
            return
        if cmd.kind == "push" and body.kind == "push" and body.work == cmd.task \
                and not body.moving:
            return  # a new goal for the box it pushes: this world pushes to the task's end
        self._halt(body)
        body.token += 1
        body.kind = cmd.kind
        prev_work, body.work = body.work, cmd.task
        if body.docked and cmd.kind != "dock":
            body.docked = ""
        if prev_work and prev_work != cmd.task:
            self._presence_changed(prev_work)
        k = cmd.kind
        if k in ("goto", "inspect"):
            self._move(body, (cmd.x, cmd.y))
        elif k == "dwell":
            self._presence_changed(cmd.task)
        elif k == "push":
            self._presence_changed(cmd.task)
        elif k == "grip":
            self._grip(body, cmd.target)
        elif k == "release":
            self._release(body)
        elif k == "dock":
            body.docked = cmd.target
            self._presence_changed(cmd.task)
        elif k == "board":
            self._board(body, cmd.target)
        elif k == "alight":
            self._alight(body)
        elif k == "stop":
            body.work = ""
            if prev_work:
                self._presence_changed(prev_work)
        self._update(body)

    def kill(self, robot: str) -> None:
        body = self.bodies[robot]
        self._halt(body)
        body.alive = False
        if body.carrying:
            self.items[body.carrying] = body.pos
            self.holder.pop(body.carrying, None)
            self.moved.add(body.carrying)
            body.carrying = ""
        work, body.work = body.work, ""
        if work:
            self._presence_changed(work)

    # ------------------------------------------------------------------ motion
    def _move(self, body: SimBody, goal: Point) -> None:
        start = body.pos
        d = 0.0 if self.m.zero_travel else distance(start, goal)
        body.a, body.b, body.t0 = start, goal, self.now
        body.t1 = self.now + d / max(body.speed, 1e-6)
        self._at(body.t1, "arrive", body.robot, body.token)

    def _halt(self, body: SimBody) -> None:
        if body.moving:
            p = body.position(self.now)
            self._drive(body, distance(body.a, p))
            body.pos = p
            body.t1 = -1.0
            self._carry_along(body)

    def _drive(self, body: SimBody, d: float) -> None:
        rt = self.m.robot_type(body.robot)
        self.distance[body.robot] += d
        body.battery = max(0.0, body.battery - rt.battery.move * d)
        if body.battery <= 0.0 and not body.stopped:
            body.stopped = True

    def _carry_along(self, body: SimBody) -> None:
        if body.carrying:
            self.items[body.carrying] = body.pos
            self.moved.add(body.carrying)
        for other in self.bodies.values():
            if other.carrier == body.robot:
                other.pos = body.pos
                self._update(other)

    def _arrive(self, robot: str, token: int) -> None:
        body = self.bodies[robot]
        if token != body.token or not body.alive or not body.moving:
            return
        self._drive(body, distance(body.a, body.b))
        body.pos, body.t1 = body.b, -1.0
        self._carry_along(body)
        if body.kind == "inspect" and body.work:
            tp = self.tasks.get(body.work)
            if tp is not None and not tp.achieved:
                # As the world does: a point counts once the robot stayed there its duration.
                self._start(tp, (robot,))
                self._at(self.now + tp.task.duration * tp.scale, "visit", robot, body.token)
        self._update(body)

    def _visit_due(self, robot: str, token: int) -> None:
        body = self.bodies[robot]
        if token != body.token or not body.alive or body.moving or body.kind != "inspect":
            return
        tp = self.tasks.get(body.work)
        if tp is not None and not tp.achieved:
            self._visit(body, tp)

    def _visit(self, body: SimBody, tp: TaskPhys) -> None:
        task = tp.task
        if not self.m.robot_type(body.robot).has_all(task.reqcap):
            return
        for i, p in enumerate(task.points):
            if distance(p, body.pos) <= 0.3 or self.m.zero_travel:
                tp.visited.add(i)
        tp.robots = (body.robot,)
        self._start(tp, (body.robot,))
        if len(tp.visited) == len(task.points):
            self._achieve(tp)
        else:
            left = len(task.points) - len(tp.visited)
            self.events.append(TaskEvent(task=task.id, state="progress",
                                         progress=len(tp.visited) / len(task.points),
                                         remaining=float(left), robots=(body.robot,)))

    # ------------------------------------------------------------------ items and boarding
    def _grip(self, body: SimBody, item: str) -> None:
        if item not in self.items or item in self.holder or body.carrying:
            return
        if not self.m.zero_travel and distance(self.items[item], body.pos) > REACH:
            return
        self.holder[item] = body.robot
        body.carrying = item
        self.items[item] = body.pos
        for tp in self.tasks.values():
            if tp.task.type == "carry" and tp.task.object == item:
                self._start(tp, (body.robot,))

    def _release(self, body: SimBody) -> None:
        item = body.carrying
        if not item:
            return
        body.carrying = ""
        self.holder.pop(item, None)
        self.items[item] = body.pos
        self.moved.add(item)
        for tp in self.tasks.values():
            t = tp.task
            if t.type == "carry" and t.object == item and not tp.achieved:
                if self.m.zero_travel or self.m.arena.zone(t.target).rect.contains(*body.pos):
                    self._achieve(tp)

    def _board(self, body: SimBody, carrier: str) -> None:
        c = self.bodies.get(carrier)
        if c is None or not c.alive or c.robot == body.robot:
            return
        if not self.m.zero_travel and distance(c.position(self.now), body.pos) > REACH * 2:
            return
        body.carrier = carrier
        tp = self.tasks.get(body.work)
        if tp is not None:
            self._start(tp, (body.robot, carrier))

    def _alight(self, body: SimBody) -> None:
        if not body.carrier:
            return
        c = self.bodies[body.carrier]
        body.pos = c.position(self.now)
        body.carrier = ""
        tp = self.tasks.get(body.work)
        if tp is not None and tp.task.type == "board" and not tp.achieved:
            if self.m.zero_travel or self.m.arena.zone(tp.task.target).rect.contains(*body.pos):
                self._achieve(tp)

    # ------------------------------------------------------------------ work: dwell, push, dock
    def _workers(self, tp: TaskPhys) -> list[str]:
        t = tp.task
        out = []
        for b in self.bodies.values():
            if not b.alive or b.stopped or b.work != t.id or b.moving:
                continue
            if b.kind not in ("dwell", "push", "dock"):
                continue
            if not self.m.zero_travel and t.type == "dwell" and \
                    distance(b.pos, self.m.task_start(t)) > 0.5:
                continue
            out.append(b.robot)
        return sorted(out)

    def _presence_changed(self, task_id: str) -> None:
        tp = self.tasks.get(task_id)
        if tp is None or tp.achieved:
            return
        t = tp.task
        workers = self._workers(tp)
        if t.type == "push":
            self._push_update(tp, workers)
            return
        if t.type == "recharge":
            self._charge_update(tp, workers)
            return
        if t.type != "dwell":
            return
        running = bool(workers) and can_fill(self.m, t, workers)
        if running and tp.running_since < 0:
            tp.running_since = self.now
            tp.token += 1
            left = max(0.0, t.duration * tp.scale - tp.done_work)
            self._at(self.now + left, "done", t.id, tp.token)
            self._start(tp, tuple(workers))
        elif not running and tp.running_since >= 0:
            self._accumulate(tp)
            tp.token += 1
            self.events.append(TaskEvent(task=t.id, state="interrupted",
                                         progress=self._progress(tp), robots=tuple(workers)))

    def _accumulate(self, tp: TaskPhys) -> None:
        spent = self.now - tp.running_since
        tp.done_work += spent
        tp.running_since = -1.0
        for r in tp.robots:
            b = self.bodies[r]
            if b.alive:
                b.battery = max(0.0, b.battery - self.m.robot_type(r).battery.work * spent)

    def _progress(self, tp: TaskPhys) -> float:
        total = tp.task.duration * tp.scale
        return 1.0 if total <= 0 else min(1.0, tp.done_work / total)

    def _work_done(self, task_id: str, token: int) -> None:
        tp = self.tasks[task_id]
        if tp.achieved or token != tp.token:
            return
        t = tp.task
        if t.type == "dwell":
            self._accumulate(tp)
            self._achieve(tp)
        elif t.type == "push":
            self._push_arrived(tp)
        elif t.type == "recharge":
            self._charge_done(tp)

    def _push_update(self, tp: TaskPhys, pushers: list[str]) -> None:
        t = tp.task
        box = self.m.box(t.object)
        friction = box.mass * GRAVITY * box.friction
        force = sum(self.m.robot_type(r).force for r in pushers)
        tp.token += 1
        if tp.running_since >= 0:  # the box was moving: it stops where it is now
            self.boxes[t.object] = self._box_position(tp)
            self.moved.add(t.object)
            tp.running_since = -1.0
        if not pushers:
            tp.blocked_since = -1.0
            return
        if force + 1e-9 < friction:
            if tp.blocked_since < 0:
                tp.blocked_since = self.now
                self._at(self.now + BLOCK_AFTER, "blocked", t.id, tp.token)
            return
        tp.blocked_since = -1.0
        goal = self.m.task_end(t)
        speed = min(self.m.robot_type(r).speed for r in pushers) * PUSH_SPEED_FACTOR
        d = 0.0 if self.m.zero_travel else push_way(self.boxes[t.object], goal)
        tp.running_since = self.now
        tp.robots = tuple(pushers)
        tp.done_work = d / max(speed, 1e-6) * tp.scale  # seconds until the box arrives
        self._at(self.now + tp.done_work, "done", t.id, tp.token)
        self._start(tp, tuple(pushers))

    def _box_position(self, tp: TaskPhys) -> Point:
        start = self.boxes[tp.task.object]
        goal = self.m.task_end(tp.task)
        if tp.done_work <= 0:
            return goal
        f = min(1.0, (self.now - tp.running_since) / tp.done_work)
        return (start[0] + (goal[0] - start[0]) * f, start[1] + (goal[1] - start[1]) * f)

    def _push_arrived(self, tp: TaskPhys) -> None:
        goal = self.m.task_end(tp.task)
        self.boxes[tp.task.object] = goal
        self.moved.add(tp.task.object)
        for r in tp.robots:
            b = self.bodies[r]
            if b.alive:
                d = distance(b.pos, goal)
                self._drive(b, d)
                b.pos = goal
                self._update(b)
        tp.running_since = -1.0
        self._achieve(tp)

    def _check_blocked(self, task_id: str, token: int) -> None:
        tp = self.tasks[task_id]
        if tp.achieved or token != tp.token or tp.blocked_since < 0:
            return
        t = tp.task
        box = self.m.box(t.object)
        friction = box.mass * GRAVITY * box.friction
        forces = sorted((rt.force for rt in self.m.robot_types.values()
                         if rt.has_all(t.reqcap)), reverse=True) or [1.0]
        need = max(1, math.ceil(friction / max(forces[0], 1e-6)))
        self.events.append(TaskEvent(task=t.id, state="blocked", progress=0.0,
                                     robots=tuple(self._workers(tp)), reqno=min(need, 1000),
                                     detail="box does not move"))

    def _charge_update(self, tp: TaskPhys, robots: list[str]) -> None:
        if not robots or tp.running_since >= 0:
            return
        r = robots[0]
        b = self.bodies[r]
        rt = self.m.robot_type(r)
        charger = self.m.arena.charger(tp.task.target) if tp.task.target else None
        rate = (charger.rate if charger and charger.rate > 0 else rt.battery.charge)
        tp.running_since = self.now
        tp.robots = (r,)
        tp.token += 1
        self._at(self.now + (rt.battery.capacity - b.battery) / max(rate, 1e-6), "done",
                 tp.task.id, tp.token)
        self._start(tp, (r,))

    def _charge_done(self, tp: TaskPhys) -> None:
        for r in tp.robots:
            b = self.bodies[r]
            b.battery = self.m.robot_type(r).battery.capacity
            self._update(b)
        self._achieve(tp)

    # ------------------------------------------------------------------ reporting
    def _start(self, tp: TaskPhys, robots: tuple[str, ...]) -> None:
        if tp.started:
            return
        tp.started = True
        tp.robots = robots
        left = float(len(tp.task.points) - len(tp.visited)) if tp.task.type == "inspect" else 0.0
        self.events.append(TaskEvent(task=tp.task.id, state="started", progress=0.0,
                                     remaining=left, robots=robots))

    def _achieve(self, tp: TaskPhys) -> None:
        if tp.achieved:
            return
        if not tp.started:
            self._start(tp, tp.robots)
        tp.achieved = True
        self.events.append(TaskEvent(task=tp.task.id, state="achieved", progress=1.0,
                                     robots=tp.robots))

    def _update(self, body: SimBody) -> None:
        if not body.alive:
            return
        p = body.position(self.now)
        self.updates[body.robot] = BodyUpdate(now=self.now, x=p[0], y=p[1],
                                              battery=body.battery, moving=body.moving,
                                              carrying=body.carrying, stopped=body.stopped)

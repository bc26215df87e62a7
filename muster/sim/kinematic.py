"""The kinematic world of `muster sim`: straight-line motion, dwell timers, simple task physics.

Event-driven rather than stepped: a motion or a work period ends at a computed time, so a run
costs per event, not per tick. It plays the world's role on the in-memory bus: it applies the
body commands the cores publish, decides when tasks are physically achieved, and reports task
events and body updates. The pymunk world (world/) is the faithful one; this one is for
thousands of fast, deterministic missions.

This module moves the bodies (commands, motion, items, boarding) and keeps the clock; what each
task type means physically is its handler's (`muster.sim.kinematic_tasks`).

Actual durations may differ from the nominal ones (`duration_noise`): each task's work takes
nominal x a factor drawn once per task, which the robots never see in advance. Travel may
differ too (`travel_noise`): each robot drives at its type's speed x a factor drawn once per
robot (from a source of its own, so the duration factors of a seed stay what they were).
"""

from __future__ import annotations

import heapq
import itertools
import random
from collections.abc import Callable

from agent.events import BodyUpdate
from missions.model import Mission, Point, distance
from protocol.messages import Command, ObjectState, TaskEvent

from .kinematic_state import SimBody, TaskPhys
from .kinematic_tasks import BLOCKED, DONE, TASK_KINDS, VISIT, TaskKind

REACH = 0.6  # m: grip/board distance
ARRIVE = "arrive"  # the timer of a body's motion

# What a body command does; every handler gets (body, command, the task it worked on before).
CommandHandler = Callable[[SimBody, Command, str], None]


class KinematicWorld:
    def __init__(self, mission: Mission, *, seed: int = 0, duration_noise: float = 0.0,
                 travel_noise: float = 0.0):
        self.m = mission
        rng = random.Random(seed)
        drive = random.Random(f"{seed}:travel")
        self.bodies: dict[str, SimBody] = {}
        for r in mission.robots:
            rt = mission.robot_types[r.type]
            speed = rt.speed
            if travel_noise > 0:
                speed *= max(0.05, 1.0 + drive.uniform(-travel_noise, travel_noise))
            self.bodies[r.id] = SimBody(r.id, (r.pose[0], r.pose[1]), rt.battery.capacity, speed)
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
        self._fire: dict[str, Callable[[str, int], None]] = {
            ARRIVE: self._arrive, VISIT: self._visit_due, DONE: self._work_due,
            BLOCKED: self._blocked_due}
        self._commands = self._command_handlers()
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
            self._fire[kind](ident, token)
        self.now = max(self.now, t)

    def at(self, t: float, kind: str, ident: str, token: int) -> None:
        """Fire timer `kind` for robot or task `ident` at `t`, unless `token` is stale then."""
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
        handler = self._commands.get(cmd.kind)
        if handler is not None:
            handler(body, cmd, prev_work)
        self.update(body)

    def _command_handlers(self) -> dict[str, CommandHandler]:
        def move(body: SimBody, cmd: Command, _: str) -> None:
            self._move(body, (cmd.x, cmd.y))

        def work(body: SimBody, cmd: Command, _: str) -> None:
            self._presence_changed(cmd.task)

        def dock(body: SimBody, cmd: Command, _: str) -> None:
            body.docked = cmd.target
            self._presence_changed(cmd.task)

        def stop(body: SimBody, _: Command, prev_work: str) -> None:
            body.work = ""
            if prev_work:
                self._presence_changed(prev_work)

        return {"goto": move, "inspect": move, "dwell": work, "push": work, "dock": dock,
                "grip": lambda body, cmd, _: self._grip(body, cmd.target),
                "release": lambda body, cmd, _: self._release(body),
                "board": lambda body, cmd, _: self._board(body, cmd.target),
                "alight": lambda body, cmd, _: self._alight(body), "stop": stop}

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
        self.at(body.t1, ARRIVE, body.robot, body.token)

    def _halt(self, body: SimBody) -> None:
        if body.moving:
            p = body.position(self.now)
            self.drive(body, distance(body.a, p))
            body.pos = p
            body.t1 = -1.0
            self._carry_along(body)

    def drive(self, body: SimBody, d: float) -> None:
        """`body` drove `d` metres: its odometer and battery say so."""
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
                self.update(other)

    def _arrive(self, robot: str, token: int) -> None:
        body = self.bodies[robot]
        if token != body.token or not body.alive or not body.moving:
            return
        self.drive(body, distance(body.a, body.b))
        body.pos, body.t1 = body.b, -1.0
        self._carry_along(body)
        if body.kind == "inspect" and body.work:
            tp = self.tasks.get(body.work)
            if tp is not None and not tp.achieved:
                self._kind(tp).arrived(self, tp, body)
        self.update(body)

    def _visit_due(self, robot: str, token: int) -> None:
        body = self.bodies[robot]
        if token != body.token or not body.alive or body.moving or body.kind != "inspect":
            return
        tp = self.tasks.get(body.work)
        if tp is not None and not tp.achieved:
            self._kind(tp).visit_due(self, tp, body)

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
            self._kind(tp).gripped(self, tp, body, item)

    def _release(self, body: SimBody) -> None:
        item = body.carrying
        if not item:
            return
        body.carrying = ""
        self.holder.pop(item, None)
        self.items[item] = body.pos
        self.moved.add(item)
        for tp in self.tasks.values():
            self._kind(tp).released(self, tp, body, item)

    def _board(self, body: SimBody, carrier: str) -> None:
        c = self.bodies.get(carrier)
        if c is None or not c.alive or c.robot == body.robot:
            return
        if not self.m.zero_travel and distance(c.position(self.now), body.pos) > REACH * 2:
            return
        body.carrier = carrier
        tp = self.tasks.get(body.work)
        if tp is not None:
            self.start(tp, (body.robot, carrier))

    def _alight(self, body: SimBody) -> None:
        if not body.carrier:
            return
        c = self.bodies[body.carrier]
        body.pos = c.position(self.now)
        body.carrier = ""
        tp = self.tasks.get(body.work)
        if tp is not None and not tp.achieved:
            self._kind(tp).alighted(self, tp, body)

    # ------------------------------------------------------------------ tasks
    def _kind(self, tp: TaskPhys) -> TaskKind:
        return TASK_KINDS[tp.task.type]

    def _presence_changed(self, task_id: str) -> None:
        tp = self.tasks.get(task_id)
        if tp is None or tp.achieved:
            return
        kind = self._kind(tp)
        kind.presence_changed(self, tp, kind.workers(self, tp))

    def _live_task(self, task_id: str, token: int) -> TaskPhys | None:
        """The task a timer was set for, unless it is achieved or the timer is stale."""
        tp = self.tasks[task_id]
        return None if tp.achieved or token != tp.token else tp

    def _work_due(self, task_id: str, token: int) -> None:
        if (tp := self._live_task(task_id, token)) is not None:
            self._kind(tp).work_done(self, tp)

    def _blocked_due(self, task_id: str, token: int) -> None:
        if (tp := self._live_task(task_id, token)) is not None:
            self._kind(tp).blocked_due(self, tp)

    # ------------------------------------------------------------------ reporting
    def start(self, tp: TaskPhys, robots: tuple[str, ...]) -> None:
        """Report the task started by `robots` (once)."""
        if tp.started:
            return
        tp.started = True
        tp.robots = robots
        self.events.append(TaskEvent(task=tp.task.id, state="started", progress=0.0,
                                     remaining=self._kind(tp).remaining(tp), robots=robots))

    def achieve(self, tp: TaskPhys) -> None:
        """Report the task achieved (once; started first if it was not)."""
        if tp.achieved:
            return
        if not tp.started:
            self.start(tp, tp.robots)
        tp.achieved = True
        self.events.append(TaskEvent(task=tp.task.id, state="achieved", progress=1.0,
                                     robots=tp.robots))

    def update(self, body: SimBody) -> None:
        """Report `body` as it is now (the newest report per robot is kept until drained)."""
        if not body.alive:
            return
        p = body.position(self.now)
        self.updates[body.robot] = BodyUpdate(now=self.now, x=p[0], y=p[1],
                                              battery=body.battery, moving=body.moving,
                                              carrying=body.carrying, stopped=body.stopped)

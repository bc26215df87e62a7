"""A scripted crew for the world: runs a mission's tasks with no agents and no messaging.

Used by `muster bench world --mission` and by the world's physics tests on the mission library.
It is a stand-in for the agents, not an allocation strategy: each task whose predecessors are
achieved takes the nearest idle robots that fill its roles, and each member follows a fixed
program of body commands for the task type (goto, grip, release, push, inspect, dwell, dock,
board, alight), waiting on what the world reports (arrival, holding, achievement).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

from missions.model import Mission, Task
from protocol.messages import Command

Wait = Callable[[], bool]
Program = Iterator["Command | Wait"]


class Crew:
    def __init__(self, sim):
        self.sim = sim
        self.m: Mission = sim.mission
        self.programs: dict[str, Program] = {}  # robot -> program
        self.waiting: dict[str, Wait | None] = {}
        self.assigned: dict[str, list[str]] = {}  # task -> robots
        self.done: set[str] = set()

    # ------------------------------------------------------------------ public

    def tick(self) -> None:
        """Call every few steps: frees finished crews, staffs ready tasks, runs programs."""
        tasks = self.sim.tasks
        for tid, members in list(self.assigned.items()):
            if tasks.achieved(tid):
                for rid in members:
                    if self.programs.get(rid) is not None and self.waiting.get(rid) is None:
                        continue
                    self.programs.pop(rid, None)
                    self.waiting.pop(rid, None)
                    if self.sim.bodies.robots[rid].carrier:  # a rider cut off before its alight
                        self.sim.apply(Command(robot=rid, kind="alight", task=""))
                del self.assigned[tid]
                self.done.add(tid)
        for task in self.m.tasks:
            if task.id in self.assigned or task.id in self.done or tasks.achieved(task.id):
                continue
            if all(tasks.achieved(d) for d in task.deps):
                self._staff(task)
        for rid in list(self.programs):
            self._run(rid)

    def finished(self) -> bool:
        return all(self.sim.tasks.achieved(t.id) for t in self.m.tasks)

    # ------------------------------------------------------------------ staffing

    def _busy(self) -> set[str]:
        return {r for members in self.assigned.values() for r in members} | set(self.programs)

    def _staff(self, task: Task) -> None:
        busy = self._busy()
        free = [rb for rid, rb in self.sim.bodies.robots.items()
                if rid not in busy and not rb.stopped]
        sx, sy = self.m.task_start(task)
        free.sort(key=lambda rb: (math.hypot(rb.last_pos[0] - sx, rb.last_pos[1] - sy), rb.id))
        members: list[list[str]] = []
        taken: set[str] = set()
        for role in task.roles:
            got = [rb.id for rb in free
                   if rb.id not in taken and rb.has_all(role.caps)][:role.count]
            if len(got) < role.count:
                return
            taken.update(got)
            members.append(got)
        self.assigned[task.id] = [r for g in members for r in g]
        for k, rid in enumerate(self.assigned[task.id]):
            self.programs[rid] = self._program(task, rid, k, members)
            self.waiting[rid] = None

    def _run(self, rid: str) -> None:
        prog = self.programs[rid]
        while True:
            w = self.waiting.get(rid)
            if w is not None and not w():
                return
            self.waiting[rid] = None
            try:
                step = next(prog)
            except StopIteration:
                self.waiting[rid] = lambda: False  # holds its place until the task is achieved
                return
            if isinstance(step, Command):
                self.sim.apply(step)
            else:
                self.waiting[rid] = step

    # ------------------------------------------------------------------ programs

    def _program(self, task: Task, rid: str, k: int, members: list[list[str]]) -> Program:
        return getattr(self, "_" + task.type)(task, rid, k, members)

    def _arrived(self, rid: str) -> Wait:
        rb = self.sim.bodies.robots[rid]
        return lambda: rb.arrived

    def _zone_centre(self, task: Task) -> tuple[float, float]:
        return self.m.arena.zone(task.target).rect.center

    def _goto(self, rid, task, x, y) -> Program:
        yield Command(robot=rid, kind="goto", task=task.id, x=x, y=y)
        yield self._arrived(rid)

    def _push(self, task, rid, k, members):
        gx, gy = self._zone_centre(task)
        yield Command(robot=rid, kind="push", task=task.id, target=task.object, x=gx, y=gy)

    def _carry(self, task, rid, k, members):
        if k > 0:
            return
        item = self.m.item(task.object)
        yield from self._goto(rid, task, *item.pos)
        yield Command(robot=rid, kind="grip", task=task.id, target=item.id)
        rb = self.sim.bodies.robots[rid]
        yield lambda: rb.carrying == item.id
        yield from self._goto(rid, task, *self._zone_centre(task))
        yield Command(robot=rid, kind="release", task=task.id)

    def _inspect(self, task, rid, k, members):
        if k > 0:
            return
        for x, y in task.points or (self.m.task_start(task),):
            yield Command(robot=rid, kind="inspect", task=task.id, x=x, y=y)
            yield self._arrived(rid)
            t_end = self.sim.time + task.duration + 0.3
            yield lambda t_end=t_end: self.sim.time >= t_end

    def _dwell(self, task, rid, k, members):
        x, y = self.m.task_start(task)
        yield Command(robot=rid, kind="dwell", task=task.id, x=x, y=y, duration=task.duration)

    def _recharge(self, task, rid, k, members):
        yield Command(robot=rid, kind="dock", task=task.id, target=task.target)

    def _board(self, task, rid, k, members):
        carrier, rider = members[0][0], members[1][0]
        bodies = self.sim.bodies.robots
        if rid == carrier:
            r = bodies[rider]
            yield Command(robot=rid, kind="goto", task=task.id, x=r.last_pos[0], y=r.last_pos[1])
            yield lambda: bodies[rider].carrier == carrier
            yield from self._goto(rid, task, *self._zone_centre(task))
            return
        c, me = bodies[carrier], bodies[rid]
        reach = c.radius + me.radius + 0.45
        yield lambda: math.dist(c.last_pos, me.last_pos) < reach
        yield Command(robot=rid, kind="board", task=task.id, target=carrier)
        yield lambda: self.sim.tasks.achieved(task.id)
        yield Command(robot=rid, kind="alight", task="")

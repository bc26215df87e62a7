"""Execution controllers: how a coalition member turns its task into body commands.

Each task type is a short sequence of phases. `approach` drives to where the task begins;
arriving there makes the member `ready` (announced with a Join(ready=True)); when every member is
ready the coalition starts in sync and the member walks through the type's work steps, each a
body command whose completion is seen in the body updates (arrival, item held...). Whether the
task is achieved is always the world's call, never the controller's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from missions.model import Mission, Point, Task, distance
from protocol.messages import Command

ARRIVE_TOLERANCE = 0.35  # metres: close enough to count as arrived
PUSH_STANDOFF = 0.15  # metres between the robot's rim and the box side it pushes
# Every member of a coalition approaches the same point, so all but the first find it taken
# and the world stops them nearby (world/controller.py STUCK_NEAR: a crowded spot). A body
# stopped within crowd_near(task) of its approach point has therefore arrived, for the task
# types whose work command places the body itself (push: behind a box face; dwell: anywhere
# within the world's presence radius 0.75 + 0.5 sqrt(reqno), the same formula), so being a
# little off costs nothing; a grip still needs the exact spot.
SELF_PLACING = ("push", "dwell")
# The same crowding at a carry's drop-off: the zone centre may be taken (by the box another
# coalition pushed there, or a robot), and the world stops the carrier within STUCK_NEAR of it;
# inside the zone that is as good as the centre, since the item only has to lie in the zone.
STUCK_NEAR = 1.0
ZONE_MARGIN = 0.1


def crowd_near(task: Task) -> float:
    return 0.75 + 0.5 * math.sqrt(max(1, task.reqno))


@dataclass
class Body:
    x: float = 0.0
    y: float = 0.0
    battery: float = 0.0
    moving: bool = False
    carrying: str = ""
    stopped: bool = False

    @property
    def pos(self) -> Point:
        return (self.x, self.y)


@dataclass
class Controller:
    mission: Mission
    robot: str
    task: Task
    phase: str = "approach"  # approach -> ready -> work -> (work steps) -> finished
    step: int = 0  # index of the current work step
    goal: Point | None = None  # where the current step drives to
    issued: list[Command] = field(default_factory=list)

    # ---------------------------------------------------------------- public
    def begin(self, body: Body) -> list[Command]:
        """Start approaching; returns the commands to send now."""
        p = self.approach_point()
        if self.mission.zero_travel or distance(body.pos, p) <= ARRIVE_TOLERANCE:
            self.phase = "ready"
            return []
        self.goal = p
        return [self._cmd("goto", x=p[0], y=p[1])]

    def on_body(self, body: Body) -> list[Command]:
        """React to a body update: arrivals complete approach and work steps."""
        if self.phase == "approach" and self._arrived(body):
            self.phase = "ready"
            return []
        if self.phase == "work":
            return self._advance(body)
        return []

    def start(self, body: Body) -> list[Command]:
        """The synchronised start: every member is ready."""
        self.phase = "work"
        self.step = 0
        return self._step_commands(body)

    def stop(self) -> list[Command]:
        return [self._cmd("stop")]

    @property
    def ready(self) -> bool:
        return self.phase in ("ready", "work", "finished")

    # ---------------------------------------------------------------- internals
    def approach_point(self) -> Point:
        m, t = self.mission, self.task
        start = m.task_start(t)
        if t.type == "push" and t.object and not m.zero_travel:
            box = m.box(t.object)
            goal = m.task_end(t)
            dx, dy = start[0] - goal[0], start[1] - goal[1]
            n = math.hypot(dx, dy) or 1.0
            rt = m.robot_type(self.robot)
            off = max(box.size) / 2.0 + rt.radius + PUSH_STANDOFF
            return (start[0] + dx / n * off, start[1] + dy / n * off)
        return start

    def _arrived(self, body: Body) -> bool:
        if self.goal is None:
            return True
        if body.moving:
            return False
        d = distance(body.pos, self.goal)
        if d <= ARRIVE_TOLERANCE:
            return True
        t = self.task
        if self.phase == "approach":
            return t.type in SELF_PLACING and d <= crowd_near(t)
        return (t.type == "carry" and self.phase == "work" and d <= STUCK_NEAR and bool(t.target)
                and self.mission.arena.zone(t.target).rect.contains(body.x, body.y,
                                                                    ZONE_MARGIN))

    def _steps(self) -> list[tuple[str, Point | None]]:
        """(command kind, point to reach before the next step) for the task's type."""
        m, t = self.mission, self.task
        if t.type == "carry":
            return [("grip", None), ("goto", m.task_end(t)), ("release", None)]
        if t.type == "inspect":
            return [("inspect", p) for p in t.points]
        if t.type == "push":
            return [("push", None)]
        if t.type == "recharge":
            return [("dock", None)]
        if t.type == "board":
            return [("board", None)]
        return [("dwell", None)]

    def _step_commands(self, body: Body) -> list[Command]:
        steps = self._steps()
        if self.step >= len(steps):
            self.phase = "finished"
            return []
        kind, point = steps[self.step]
        m, t = self.mission, self.task
        self.goal = point
        if kind == "goto" and point is not None:
            return [self._cmd("goto", x=point[0], y=point[1])]
        if kind == "inspect" and point is not None:
            return [self._cmd("inspect", x=point[0], y=point[1], duration=t.duration)]
        if kind == "grip":
            self.goal = None
            return [self._cmd("grip", target=t.object)]
        if kind == "release":
            self.goal = None
            return [self._cmd("release", target=t.object)]
        if kind == "push":
            end = m.task_end(t)
            return [self._cmd("push", target=t.object, x=end[0], y=end[1])]
        if kind == "dock":
            c = m.task_start(t)
            return [self._cmd("dock", target=t.target, x=c[0], y=c[1])]
        if kind == "board":
            end = m.task_end(t)
            return [self._cmd("board", target=t.target, x=end[0], y=end[1])]
        loc = m.task_start(t)
        return [self._cmd("dwell", x=loc[0], y=loc[1], duration=t.duration)]

    def _advance(self, body: Body) -> list[Command]:
        steps = self._steps()
        if self.step >= len(steps):
            return []
        kind, _ = steps[self.step]
        done = False
        if kind in ("goto", "inspect"):
            done = self._arrived(body)
        elif kind == "grip":
            done = body.carrying == self.task.object
        elif kind == "release":
            done = body.carrying == ""
        if not done:
            return []
        self.step += 1
        return self._step_commands(body)

    def _cmd(self, kind: str, *, x: float = 0.0, y: float = 0.0, target: str = "",
             duration: float = 0.0) -> Command:
        c = Command(robot=self.robot, kind=kind, task=self.task.id, x=x, y=y, target=target,
                    duration=duration)
        self.issued.append(c)
        return c

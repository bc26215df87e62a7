"""The stall watchdog: a member that makes no progress on its task for a bounded time gives up.

Nothing else ends a task that stopped moving: a carrier jammed at the edge of a crowded zone, a
pusher whose box will not budge, a body whose battery ran out. Each member watches its own part
(docs/runtime.md, "Giving up a stalled task"):

- progress is a step of its execution controller (a new phase or step, an item gripped or let
  go), getting PROGRESS_MOVE closer to the point it drives to than it ever was on this step, or
  the world reporting more of the task done (or its start);
- while it waits on others (ready for a synchronised start that has not come, or in a
  coalition short of members) it is not stalled: the others are, or the leader's recruiting
  bound ends the wait;
- the bound on a progress-free stretch is `stall_after`, plus twice the task's nominal
  execution time (Table I: a dwell or an inspection point holds still that long by design, a
  push takes the box's drive), plus TRAVEL_ALLOWANCE times the drive left to the step's goal
  at the robot's speed (a body may report only its start and its arrival, as the kinematic
  world of `muster sim` does): 20 s plus the work and the drive, with the defaults;
- an **obstruction** is shorter: once the world reports the task blocked while as many robots
  work it as it says are needed (its `reqno`: a box that enough pushers press on and that does
  not move), the bound is `stall_after` from that report; only progress ends it. Waiting
  twice a push's whole drive for a box wedged at a wall or against other boxes cost 84-107 s
  per attempt at 30 robots.

Pure: the core feeds it and asks which of its coalitions are stalled at a given sim time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from missions.model import Mission, Task, distance
from missions.timing import TRAVEL_ALLOWANCE, stall_bound  # (the monitor marks stalls by it)
from protocol.messages import TaskEvent

from .execution import Body, Controller

PROGRESS_MOVE = 0.3  # m closer to the current goal than ever on this step
WORLD_STEP = 0.01  # a rise of the world's progress that counts


@dataclass
class _Watch:
    since: float  # sim time of the last progress
    mark: tuple = ()  # (phase, step, carrying) at the last progress
    best: float = math.inf  # nearest distance to the step's goal so far
    world: float = -1.0  # the world's progress at the last progress
    drive: float = 0.0  # sim s the drive left to the goal takes, at the last progress
    obstructed: float = math.inf  # sim time the world first said "blocked, though enough"


def is_obstruction(ev: TaskEvent) -> bool:
    """The world says the task is blocked although as many robots work it as it needs."""
    return ev.state == "blocked" and 0 < ev.reqno <= len(ev.robots)


class StallWatch:
    """The last progress of each coalition (by auction id) this robot works in."""

    def __init__(self, mission: Mission, speed: float, stall_after: float) -> None:
        self.mission = mission
        self.stall_after = stall_after
        self.speed = max(speed, 1e-6)
        self._w: dict[str, _Watch] = {}

    def forget(self, aid: str) -> None:
        self._w.pop(aid, None)

    def retain(self, aids: set[str]) -> None:
        for aid in [a for a in self._w if a not in aids]:
            del self._w[aid]

    def waiting(self, aid: str, now: float) -> None:
        """It waits on others: the clock starts again when it has its own work to do."""
        self._w[aid] = _Watch(since=now)

    def body(self, aid: str, ctl: Controller, body: Body, now: float) -> None:
        """A body update for a member driven by `ctl`."""
        w = self._w.get(aid)
        mark = (ctl.phase, ctl.step, body.carrying)
        if w is None:
            self._w[aid] = w = _Watch(since=now, mark=mark)
        if mark != w.mark:
            w.since, w.mark, w.best, w.drive = now, mark, math.inf, 0.0
        if ctl.goal is not None:
            d = distance(body.pos, ctl.goal)
            if d < w.best - PROGRESS_MOVE:
                w.since, w.best, w.drive = now, d, d / self.speed
            elif w.best == math.inf:
                w.best, w.drive = d, d / self.speed

    def world(self, aid: str, state: str, progress: float, now: float,
              obstructed: bool = False) -> None:
        """A world task event for the member's task; `obstructed`: it says the task is blocked
        although as many robots as it needs work it."""
        w = self._w.setdefault(aid, _Watch(since=now))
        if state == "started" or progress > w.world + WORLD_STEP:
            w.since, w.world = now, max(w.world, progress)
            w.obstructed = math.inf
        # (only progress ends an obstruction: a wedged box jiggles, and the world's events
        # went blocked, progress, blocked... while it never got further)
        if obstructed and w.obstructed == math.inf:
            w.obstructed = now

    def idle_for(self, aid: str, now: float) -> float:
        """Sim seconds since the last progress in coalition `aid` (0 when not watched)."""
        w = self._w.get(aid)
        return 0.0 if w is None else now - w.since

    def due(self, aid: str, task: Task) -> float:
        """When `aid` will be stalled if nothing progresses (inf when not watched)."""
        w = self._w.get(aid)
        if w is None:
            return math.inf
        return min(w.since + stall_bound(self.mission, task, self.speed, self.stall_after,
                                         w.drive), w.obstructed + self.stall_after)

    def stalled(self, aid: str, task: Task, now: float) -> bool:
        return now >= self.due(aid, task) - 1e-9

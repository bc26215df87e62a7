"""How long each task and robot has been in its state, and which executing tasks are stalled.

A task is **stalled** when it has been executing without progress for longer than the bound
its members give it up by (missions.timing.stall_bound at its slowest member's speed: 20 s
plus twice its nominal execution time). Progress, as the monitor can see it: the world reports
more of the task done (or a new state), the coalition changes, a member picks up or puts down
something, or a member gets STALL_MOVE nearer the task's end point than any member ever was
since the last progress. That is the robots' own rule (agent.watchdog) seen from outside: a
robot measures its distance to the goal of its current step, which the monitor does not know.

Pure: the reducer (monitor.state) feeds it what it sees, with the sim time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from missions.model import Mission, Point, distance
from missions.timing import stall_bound

if TYPE_CHECKING:
    from .state import MissionState

STALL_MOVE = 0.3  # m nearer the task's end point than ever: an approach counts as progress
WORLD_STEP = 0.01  # a rise of the world's progress that counts


@dataclass
class _Progress:
    since: float  # sim time of the last progress
    world: tuple[str, float]  # the world's (state, progress) then
    crew: tuple  # (members, ready, carrying) then
    best: float  # nearest a member came to the task's end point since then


@dataclass(frozen=True)
class Member:
    """What the stall rule needs of one coalition member."""

    id: str
    pos: Point
    carrying: str
    speed: float


class Clocks:
    """Time in state per task and robot (sim s), and the progress of executing tasks."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self._task: dict[str, tuple[str, float]] = {}  # task -> (display state, entered at)
        self._robot: dict[str, tuple[str, float]] = {}
        self._progress: dict[str, _Progress] = {}
        self._bound: dict[tuple[str, float], float] = {}

    def observe(self, state: "MissionState") -> None:
        """Take in the reducer's picture as it is now (the view does, at every frame)."""
        now = state.sim_time
        states = state.task_states()
        for tid, ti in state.tasks.items():
            st = states[tid]
            if tid not in self._task:  # first sight (a late attach): when it really began
                known = {"executing": ti.start, "achieved": ti.end}.get(st)
                self.task_state(tid, st, known if known is not None else now)
            else:
                self.task_state(tid, st, now)
            if st == "executing":
                live = [c for c in state.coalitions_of(tid) if c.executing]
                c = live[-1] if live else None
                members = tuple(self.member(state, r) for r in sorted(c.members)) if c else ()
                self.executing(tid, (ti.world, ti.progress), members,
                               frozenset(c.ready) if c else frozenset(), now)
        for rid, r in state.robots.items():
            self.robot_state(rid, "dead" if r.alive is False else (r.state or "?"), now)

    def member(self, state: "MissionState", robot: str) -> Member:
        r = state.robots[robot]
        return Member(robot, (r.x, r.y), r.carrying,
                      self.mission.robot_types[r.type].speed)

    # ------------------------------------------------------------------ inputs
    def task_state(self, task: str, state: str, now: float) -> None:
        old = self._task.get(task)
        if old is None or old[0] != state:
            self._task[task] = (state, now)
        if state != "executing":
            self._progress.pop(task, None)

    def robot_state(self, robot: str, state: str, now: float) -> None:
        old = self._robot.get(robot)
        if old is None or old[0] != state:
            self._robot[robot] = (state, now)

    def executing(self, task: str, world: tuple[str, float], members: tuple[Member, ...],
                  ready: frozenset[str], now: float) -> None:
        """An executing task as seen now: the world's (state, progress) and its members."""
        end = self.mission.task_end(self.mission.task_by_id[task])
        near = min((distance(m.pos, end) for m in members), default=math.inf)
        crew = (frozenset(m.id for m in members), ready,
                tuple(sorted((m.id, m.carrying) for m in members)))
        p = self._progress.get(task)
        if p is None or self._advanced(p, world, crew, near):
            self._progress[task] = _Progress(now, world, crew, near)
            return
        p.best = min(p.best, near)

    @staticmethod
    def _advanced(p: _Progress, world: tuple[str, float], crew: tuple, near: float) -> bool:
        return (world[0] != p.world[0] or world[1] >= p.world[1] + WORLD_STEP
                or crew != p.crew or near <= p.best - STALL_MOVE)

    def bound(self, task: str, members: tuple[Member, ...]) -> float:
        """Sim s without progress after which the task counts as stalled."""
        speed = min((m.speed for m in members), default=1.0)
        key = (task, speed)
        if key not in self._bound:
            self._bound[key] = stall_bound(self.mission, self.mission.task_by_id[task], speed)
        return self._bound[key]

    # ------------------------------------------------------------------ queries
    def task_since(self, task: str) -> float | None:
        """Sim time the task entered its current display state (None: not seen yet)."""
        entry = self._task.get(task)
        return entry[1] if entry else None

    def robot_since(self, robot: str) -> float | None:
        entry = self._robot.get(robot)
        return entry[1] if entry else None

    def without_progress(self, task: str, now: float) -> float | None:
        """Sim s since the executing task last progressed (None when it is not executing)."""
        p = self._progress.get(task)
        return None if p is None else max(0.0, now - p.since)

    def stalled(self, state: "MissionState") -> dict[str, float]:
        """Executing tasks without progress for longer than their bound: task -> sim s."""
        out: dict[str, float] = {}
        for tid, p in self._progress.items():
            idle = state.sim_time - p.since
            members = tuple(self.member(state, r) for r in sorted(p.crew[0]))
            if idle > self.bound(tid, members):
                out[tid] = idle
        return out

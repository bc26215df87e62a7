"""How long each task and robot has been in its state, and which tasks are stalled.

A task is **stalled** when it has been worked on without progress for longer than the bound
its members give it up by (missions.timing.stall_bound at its slowest member's speed: 20 s plus
twice its nominal execution time). Worked on: executing, or forming with every member on it
(its status names the task: on its way or at the start; a member still busy elsewhere makes the
coalition wait, not stall); time between coalitions does not count. Progress, as the monitor
can see it: the world reports more of the task done, the task reaches execution for the first
time, a member picks up or puts down something, or a member gets STALL_MOVE nearer the point of
the phase (the task's start while forming, its end while executing) than any member ever was
since the last progress. A coalition that gives the task up and the next that takes it over
continue one count, so a task that defeats coalition after coalition is marked, although each
robot gives up within the same bound. This is the robots' own rule (agent.watchdog) seen from
outside: a robot measures against the goal of its current step, which the monitor does not
know.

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

WORKING = ("forming", "executing")  # display states in which a task can stall
STALL_MOVE = 0.3  # m nearer the task's end point than ever: an approach counts as progress
WORLD_STEP = 0.01  # a rise of the world's progress that counts


@dataclass
class _Progress:
    quiet: float  # sim s worked on without progress (time between coalitions not counted)
    seen: float  # sim time of the last observation
    working: bool  # worked on at that observation
    world: float  # the world's progress at the last progress
    phase: int  # the furthest phase reached (0 forming, 1 executing)
    carrying: tuple  # (member, object held) at the last progress
    best: dict[int, float]  # per phase: nearest a member came to its point since then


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

    def observe(self, state: "MissionState", states: dict[str, str] | None = None) -> None:
        """Take in the reducer's picture as it is now (the view does, at every frame);
        `states`: every task's display state, when the caller has them already."""
        now = state.sim_time
        states = state.task_states() if states is None else states
        for tid, ti in state.tasks.items():
            st = states[tid]
            if tid not in self._task:  # first sight (a late attach): when it really began
                known = {"executing": ti.start, "achieved": ti.end}.get(st)
                self.task_state(tid, st, known if known is not None else now)
            else:
                self.task_state(tid, st, now)
            if st in WORKING:
                self._observe_work(state, tid, st, now)
        for rid, r in state.robots.items():
            self.robot_state(rid, "dead" if r.alive is False else (r.state or "?"), now)

    def _observe_work(self, state: "MissionState", tid: str, st: str, now: float) -> None:
        live = [c for c in state.coalitions_of(tid) if c.executing or st == "forming"]
        c = live[-1] if live else None
        members = tuple(self.member(state, r) for r in sorted(c.members)) if c else ()
        if st == "forming" and not (c and all(state.robots[r].task == tid
                                             for r in c.members)):
            self.idle(tid, now)  # a member is busy elsewhere: the coalition waits for it
            return
        self.working(tid, st, state.tasks[tid].progress, members, now)

    def member(self, state: "MissionState", robot: str) -> Member:
        r = state.robots[robot]
        return Member(robot, (r.x, r.y), r.carrying,
                      self.mission.robot_types[r.type].speed)

    # ------------------------------------------------------------------ inputs
    def task_state(self, task: str, state: str, now: float) -> None:
        old = self._task.get(task)
        if old is None or old[0] != state:
            self._task[task] = (state, now)
        if state == "achieved":
            self._progress.pop(task, None)
        elif state not in WORKING:
            self.idle(task, now)

    def robot_state(self, robot: str, state: str, now: float) -> None:
        old = self._robot.get(robot)
        if old is None or old[0] != state:
            self._robot[robot] = (state, now)

    def idle(self, task: str, now: float) -> None:
        """Nobody works on the task now (between coalitions, or waiting for a member): the
        time does not count, and what it had reached is kept."""
        p = self._progress.get(task)
        if p is not None:
            p.seen, p.working = now, False

    def working(self, task: str, phase: str, world: float, members: tuple[Member, ...],
                now: float) -> None:
        """A task worked on as seen now: `phase` "forming" (every member on its way or at its
        start) or "executing", the world's progress, its members. A coalition that gives the
        task up and the next one that takes it over continue one count: what counts is the
        task getting anywhere, not who tries."""
        t = self.mission.task_by_id[task]
        ph = 1 if phase == "executing" else 0
        goal = self.mission.task_end(t) if ph else self.mission.task_start(t)
        near = min((distance(m.pos, goal) for m in members), default=math.inf)
        carrying = tuple(sorted((m.id, m.carrying) for m in members if m.carrying))
        p = self._progress.get(task)
        if p is None or (world >= p.world + WORLD_STEP or ph > p.phase
                         or carrying != p.carrying
                         or near <= p.best.get(ph, near) - STALL_MOVE):
            self._progress[task] = _Progress(0.0, now, True, max(world, p.world if p else 0.0),
                                             max(ph, p.phase if p else 0), carrying, {ph: near})
            return
        if p.working:
            p.quiet += max(0.0, now - p.seen)
        p.seen, p.working = now, True
        p.best[ph] = min(p.best.get(ph, math.inf), near)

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
        """Sim s the task has been worked on since it last progressed (None when nobody works
        on it now)."""
        p = self._progress.get(task)
        if p is None or not p.working:
            return None
        return p.quiet + max(0.0, now - p.seen)

    def stalled(self, state: "MissionState") -> dict[str, float]:
        """Tasks worked on without progress for longer than their bound: task -> sim s."""
        out: dict[str, float] = {}
        for tid, p in self._progress.items():
            quiet = self.without_progress(tid, state.sim_time)
            if quiet is None:
                continue
            live = state.coalitions_of(tid)
            members = tuple(self.member(state, r) for r in sorted(live[-1].members)) \
                if live else ()
            if quiet > self.bound(tid, members):
                out[tid] = quiet
        return out

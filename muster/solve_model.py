"""The CP-SAT model behind `muster solve` (issue 15): a mission in, a proven (or best found)
makespan-optimal schedule out, by muster's own rules: execution times from `missions.timing`,
travel from `agent.costs` (DPTSS Table I), roles filled by capable robots, precedence, windows.

Times are integers: `SCALE` ticks per sim second, every duration and travel time rounded *up*
to a tick, so that a decoded schedule never asks a robot to be faster than muster's rules.

Two exact formulations, chosen by the mission:
- with travel: per (task, robot) an optional interval equal to the task's, whose presence is
  the sum of the robot's (task, role) literals (a robot fills at most one role of a task); per
  robot a circuit (AddCircuit) through its optional tasks and a depot node (its start pose),
  each arc a literal that enforces the drive between the end point of one task and the start
  of the next (a sequence-dependent setup); a task lasts as long as its slowest member needs;
- zero travel with interchangeable robots (PSPLIB imports: every role's capable robots are a
  class, and two classes are equal or disjoint): a cumulative per class, robots assigned after
  the solve by start time (interval graphs are perfect: a profile within capacity always has
  an assignment), which spares the solver the robots' symmetry.

ortools is imported here only: `muster solve` checks it is installed before importing this.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from ortools.sat.python import cp_model

from agent.costs import travel_time
from missions.model import Mission, Point, Task
from missions.timing import execution_time

SCALE = 100  # integer ticks per sim second
UNMODELLED = ("recharge",)  # a recharge lasts as long as the battery is empty: not modelled


class Unsolvable(Exception):
    """A mission the model does not cover (one line naming the task and the reason)."""


@dataclass(frozen=True)
class Scheduled:
    task: str
    start: float  # sim seconds
    end: float
    robots: tuple[str, ...]


@dataclass(frozen=True)
class Solution:
    status: str  # optimal, feasible, infeasible, unknown
    makespan: float | None
    bound: float | None
    wall_seconds: float
    schedule: tuple[Scheduled, ...]


def ticks(seconds: float) -> int:
    """Seconds as ticks, rounded up (a tolerance of 1e-9 keeps 0.3 * 100 from becoming 31)."""
    return max(0, math.ceil(seconds * SCALE - 1e-9))


def exec_ticks(mission: Mission, task: Task, robot: str) -> int:
    return ticks(execution_time(mission, task, mission.robot_type(robot).speed))


def travel_ticks(mission: Mission, robot: str, a: Point, b: Point) -> int:
    return ticks(travel_time(mission, mission.robot_type(robot), a, b))


def capable(mission: Mission, task: Task) -> list[list[str]]:
    """Per role of `task`, the robots that hold every capability it needs."""
    return [[r.id for r in mission.robots if mission.robot_type(r.id).has_all(role.caps)]
            for role in task.roles]


def check_supported(mission: Mission) -> None:
    for t in mission.tasks:
        if t.type in UNMODELLED:
            raise Unsolvable(f"task {t.id!r} is a recharge: muster solve does not model "
                             "battery levels over time (how long a recharge lasts)")


def _classes(mission: Mission) -> dict[frozenset[str], int] | None:
    """The robot classes of the cumulative formulation, or None when it does not apply."""
    if not mission.zero_travel:
        return None
    sets = {frozenset(c) for t in mission.tasks for c in capable(mission, t)}
    if any(a != b and a & b for a in sets for b in sets):
        return None
    return {s: len(s) for s in sets}


def horizon(mission: Mission) -> int:
    """An upper bound on any optimal makespan: every task one after the other, each by its
    slowest capable robot after the longest drive in the arena, after the latest window start."""
    diag = math.hypot(mission.arena.width, mission.arena.height)
    slowest = min(rt.speed for rt in mission.robot_types.values())
    drive = 0 if mission.zero_travel else ticks(diag / slowest)
    total = sum(drive + max(exec_ticks(mission, t, r) for c in capable(mission, t) for r in c)
                for t in mission.tasks)
    late = max((ticks(t.window[0]) for t in mission.tasks if t.window), default=0)
    return total + late + 1


class _Model:
    """The CP-SAT variables of one mission, and the decoding of a solution."""

    def __init__(self, mission: Mission) -> None:
        self.m = mission
        self.cp = cp_model.CpModel()
        h = horizon(mission)
        self.start = {t.id: self.cp.NewIntVar(0, h, f"s_{t.id}") for t in mission.tasks}
        self.end = {t.id: self.cp.NewIntVar(0, h, f"e_{t.id}") for t in mission.tasks}
        self.dur = {t.id: self.cp.NewIntVar(0, h, f"d_{t.id}") for t in mission.tasks}
        self.makespan = self.cp.NewIntVar(0, h, "makespan")
        self.present: dict[tuple[str, str], cp_model.IntVar] = {}
        self.classes = _classes(mission)
        for t in mission.tasks:
            self._task(t)
        if self.classes is not None:
            self._cumulative()
        else:
            for r in mission.robots:
                self._robot_route(r.id)
        self.cp.AddMaxEquality(self.makespan, list(self.end.values()))
        self.cp.Minimize(self.makespan)

    def _task(self, t: Task) -> None:
        cp, s, e = self.cp, self.start[t.id], self.end[t.id]
        cp.NewIntervalVar(s, self.dur[t.id], e, f"i_{t.id}")
        for d in t.deps:
            cp.Add(s >= self.end[d])
        if t.window is not None:
            cp.Add(s >= ticks(t.window[0]))
            cp.Add(e <= math.floor(t.window[1] * SCALE + 1e-9))
        if self.classes is not None:  # zero travel: a fixed duration (no distance to drive)
            cp.Add(self.dur[t.id] == exec_ticks(self.m, t, self.m.robots[0].id))
            return
        fills: dict[str, list[cp_model.IntVar]] = {}
        for k, (role, robots) in enumerate(zip(t.roles, capable(self.m, t))):
            lits = [cp.NewBoolVar(f"x_{t.id}_{k}_{r}") for r in robots]
            cp.Add(sum(lits) == role.count)
            for r, lit in zip(robots, lits):
                fills.setdefault(r, []).append(lit)
        for r, lits in fills.items():
            p = cp.NewBoolVar(f"p_{t.id}_{r}")
            cp.Add(sum(lits) == p)  # a robot fills at most one role of a task
            self.present[(t.id, r)] = p
        # The coalition works at its slowest member's pace (missions.timing.execution_time).
        cp.AddMaxEquality(self.dur[t.id], [exec_ticks(self.m, t, r) * p
                                           for (tid, r), p in self.present.items()
                                           if tid == t.id])

    def _robot_route(self, robot: str) -> None:
        """A circuit through the depot (node 0) and the tasks this robot may take; a task it
        does not take is skipped by its self-loop."""
        cp, m = self.cp, self.m
        mine = [t for t in m.tasks if (t.id, robot) in self.present]
        if not mine:
            return
        pose = m.robot_by_id[robot].pose[:2]
        arcs = [(0, 0, cp.NewBoolVar(f"idle_{robot}"))]
        for i, t in enumerate(mine, 1):
            p = self.present[(t.id, robot)]
            arcs.append((i, i, ~p))
            first = cp.NewBoolVar(f"a_{robot}_0_{t.id}")
            cp.Add(self.start[t.id] >= travel_ticks(m, robot, pose, m.task_start(t))
                   ).OnlyEnforceIf(first)
            arcs += [(0, i, first), (i, 0, cp.NewBoolVar(f"a_{robot}_{t.id}_0"))]
            for j, u in enumerate(mine, 1):
                if i == j:
                    continue
                lit = cp.NewBoolVar(f"a_{robot}_{t.id}_{u.id}")
                drive = travel_ticks(m, robot, m.task_end(t), m.task_start(u))
                cp.Add(self.start[u.id] >= self.end[t.id] + drive).OnlyEnforceIf(lit)
                arcs.append((i, j, lit))
        cp.AddCircuit(arcs)

    def _cumulative(self) -> None:
        assert self.classes is not None
        for cls, size in self.classes.items():
            intervals, demands = [], []
            for t in self.m.tasks:
                need = sum(role.count for role, c in zip(t.roles, capable(self.m, t))
                           if frozenset(c) == cls)
                if need:
                    intervals.append(self.cp.NewIntervalVar(
                        self.start[t.id], self.dur[t.id], self.end[t.id], f"c_{t.id}"))
                    demands.append(need)
            self.cp.AddCumulative(intervals, demands, size)

    def decode(self, solver: cp_model.CpSolver) -> tuple[Scheduled, ...]:
        times = {t.id: (solver.Value(self.start[t.id]), solver.Value(self.end[t.id]))
                 for t in self.m.tasks}
        if self.classes is not None:
            crew = _assign_classes(self.m, times)
        else:
            crew = {t.id: tuple(r for r in self.m.robot_by_id
                                if (t.id, r) in self.present
                                and solver.BooleanValue(self.present[(t.id, r)]))
                    for t in self.m.tasks}
        order = sorted(self.m.tasks, key=lambda t: (times[t.id], t.id))
        return tuple(Scheduled(t.id, times[t.id][0] / SCALE, times[t.id][1] / SCALE,
                               crew[t.id]) for t in order)


def _assign_classes(mission: Mission, times: dict[str, tuple[int, int]]
                    ) -> dict[str, tuple[str, ...]]:
    """Robots for a cumulative solution: by start time, each role takes the robots of its class
    free earliest (lowest id first), which never runs out while the profile fits."""
    free = {r.id: 0 for r in mission.robots}
    crew: dict[str, tuple[str, ...]] = {}
    for t in sorted(mission.tasks, key=lambda t: (times[t.id], t.id)):
        start, end = times[t.id]
        taken: list[str] = []
        for role, robots in zip(t.roles, capable(mission, t)):
            ready = [r for r in robots if free[r] <= start and r not in taken]
            taken += ready[:role.count]
        for r in taken:
            free[r] = end
        crew[t.id] = tuple(taken)
    return crew


STATUS = {cp_model.OPTIMAL: "optimal", cp_model.FEASIBLE: "feasible",
          cp_model.INFEASIBLE: "infeasible", cp_model.MODEL_INVALID: "invalid",
          cp_model.UNKNOWN: "unknown"}


def solve(mission: Mission, seconds: float = 30.0, workers: int = 2) -> Solution:
    """The makespan-optimal schedule CP-SAT finds within `seconds` with `workers` threads.
    Raises Unsolvable for a mission the model does not cover."""
    check_supported(mission)
    t0 = time.perf_counter()
    model = _Model(mission)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = seconds
    solver.parameters.num_workers = workers
    status = STATUS[solver.Solve(model.cp)]
    if status not in ("optimal", "feasible"):
        return Solution(status, None, None, round(time.perf_counter() - t0, 3), ())
    return Solution(status, solver.ObjectiveValue() / SCALE,
                    solver.BestObjectiveBound() / SCALE, round(time.perf_counter() - t0, 3),
                    model.decode(solver))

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

Optional tasks (RETIRE §3.4) are optional intervals, present or not; a task that `serves`
another is present only with it and ends before it starts; tasks sharing a party (a user) never
overlap, and a task serving another occupies its parties during that one too (the paper's user
interval in a bingo game, whose presence is the reminder's, constraints (2), (6), (7)). Battery
levels: `muster.solve_energy`.

Objectives: `makespan` (minimize it; optional tasks are then skipped unless mandatory ones need
them) and `value` (RETIRE's objective (1), lexicographic: the most value of the optional tasks
done, then the fewest recharges, then the shortest makespan), as one weighted sum whose weights
keep the orders apart.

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

from . import solve_energy
from .solve_energy import Energy

SCALE = 100  # integer ticks per sim second
OBJECTIVES = ("makespan", "value")
VALUE_SCALE = 100  # integer steps per unit of a task's value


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
    objective: str = "makespan"
    value: float | None = None  # of the optional tasks done (missions.optional.earned)
    recharges: int | None = None  # recharge tasks done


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
    if not any(t.type == "recharge" for t in mission.tasks):
        return  # (idle drain then only leaves the batteries out: solve_energy.modelled)
    for name, rt in mission.robot_types.items():
        if rt.battery.idle > 0:
            raise Unsolvable(f"robot type {name!r} drains {rt.battery.idle:g} per second idle: "
                             "muster solve models move, work and charge, not idle drain")


def _needs_routes(mission: Mission) -> bool:
    return (solve_energy.modelled(mission)
            or any(t.optional or t.parties for t in mission.tasks))


def _classes(mission: Mission) -> dict[frozenset[str], int] | None:
    """The robot classes of the cumulative formulation, or None when it does not apply."""
    if not mission.zero_travel or _needs_routes(mission):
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
    charges = sum(max(ticks(solve_energy.full_charge_seconds(mission, t, r))
                      for c in capable(mission, t) for r in c)
                  for t in mission.tasks if t.type == "recharge")
    return total + late + charges + 1


class _Model:
    """The CP-SAT variables of one mission, and the decoding of a solution."""

    def __init__(self, mission: Mission, objective: str = "makespan") -> None:
        self.m = mission
        self.cp = cp_model.CpModel()
        h = self.h = horizon(mission)
        self.start = {t.id: self.cp.NewIntVar(0, h, f"s_{t.id}") for t in mission.tasks}
        self.end = {t.id: self.cp.NewIntVar(0, h, f"e_{t.id}") for t in mission.tasks}
        self.dur = {t.id: self.cp.NewIntVar(0, h, f"d_{t.id}") for t in mission.tasks}
        self.pres = {t.id: self._presence(t) for t in mission.tasks}
        self.interval = {t.id: self.cp.NewOptionalIntervalVar(
            self.start[t.id], self.dur[t.id], self.end[t.id], self.pres[t.id], f"i_{t.id}")
            for t in mission.tasks}
        self.makespan = self.cp.NewIntVar(0, h, "makespan")
        self.present: dict[tuple[str, str], cp_model.IntVar] = {}
        self.classes = _classes(mission)
        self.energy = Energy(self.cp, mission) if solve_energy.modelled(mission) else None
        for t in mission.tasks:
            self._task(t)
        self._parties()
        if self.classes is not None:
            self._cumulative()
        else:
            for r in mission.robots:
                self._robot_route(r.id)
        for t in mission.tasks:
            self.cp.Add(self.makespan >= self.end[t.id]).OnlyEnforceIf(self.pres[t.id])
        self._objective(objective)

    def _presence(self, t: Task) -> cp_model.IntVar:
        p = self.cp.NewBoolVar(f"pres_{t.id}")
        if not t.optional:
            self.cp.Add(p == 1)
        return p

    def _objective(self, objective: str) -> None:
        if objective == "makespan":
            self.cp.Minimize(self.makespan)
            return
        # Lexicographic by weights: one recharge outweighs any makespan, one value step any
        # number of recharges (RETIRE (1) weighs recharges by 0.01 of a participation).
        recharges = [self.pres[t.id] for t in self.m.tasks if t.type == "recharge"]
        w_recharge = self.h + 1
        w_value = (len(recharges) + 1) * w_recharge
        value = sum(round(t.value * VALUE_SCALE) * self.pres[t.id]
                    for t in self.m.tasks if t.optional and t.value)
        self.cp.Maximize(w_value * value - w_recharge * sum(recharges) - self.makespan)
        self.weights = (w_value, w_recharge)

    def _task(self, t: Task) -> None:
        cp, s, e, here = self.cp, self.start[t.id], self.end[t.id], self.pres[t.id]
        for d in t.deps:
            cp.Add(s >= self.end[d]).OnlyEnforceIf(here)
            cp.AddImplication(here, self.pres[d])
        if t.serves:
            cp.AddImplication(here, self.pres[t.serves])
            cp.Add(e <= self.start[t.serves]).OnlyEnforceIf(here)
        if t.window is not None:
            cp.Add(s >= ticks(t.window[0])).OnlyEnforceIf(here)
            cp.Add(e <= math.floor(t.window[1] * SCALE + 1e-9)).OnlyEnforceIf(here)
        if self.classes is not None:  # zero travel: a fixed duration (no distance to drive)
            cp.Add(self.dur[t.id] == exec_ticks(self.m, t, self.m.robots[0].id))
            return
        fills: dict[str, list[cp_model.IntVar]] = {}
        for k, (role, robots) in enumerate(zip(t.roles, capable(self.m, t))):
            lits = [cp.NewBoolVar(f"x_{t.id}_{k}_{r}") for r in robots]
            cp.Add(sum(lits) == role.count * here)
            for r, lit in zip(robots, lits):
                fills.setdefault(r, []).append(lit)
        for r, lits in fills.items():
            p = cp.NewBoolVar(f"p_{t.id}_{r}")
            cp.Add(sum(lits) == p)  # a robot fills at most one role of a task
            self.present[(t.id, r)] = p
            if self.energy is not None:
                self.energy.task(t, r, p, self.dur[t.id])
        if t.type == "recharge" and self.energy is not None:
            return  # (it lasts until its robots are full: solve_energy)
        # The coalition works at its slowest member's pace (missions.timing.execution_time).
        cp.AddMaxEquality(self.dur[t.id], [exec_ticks(self.m, t, r) * p
                                           for (tid, r), p in self.present.items()
                                           if tid == t.id])

    def _parties(self) -> None:
        """No overlap per party (RETIRE (2)): its tasks, and the tasks they serve while the
        server is present (the user plays the game it was reminded of)."""
        per: dict[str, list[cp_model.IntervalVar]] = {}
        for t in self.m.tasks:
            for party in t.parties:
                per.setdefault(party, []).append(self.interval[t.id])
                if t.serves:
                    g = t.serves
                    per[party].append(self.cp.NewOptionalIntervalVar(
                        self.start[g], self.dur[g], self.end[g], self.pres[t.id],
                        f"u_{party}_{t.id}"))
        for intervals in per.values():
            if len(intervals) > 1:
                self.cp.AddNoOverlap(intervals)

    def _robot_route(self, robot: str) -> None:
        """A circuit through the depot (node 0) and the tasks this robot may take; a task it
        does not take is skipped by its self-loop."""
        cp, m, en = self.cp, self.m, self.energy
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
            if en is not None:
                en.arc(first, robot, None, t)
            arcs += [(0, i, first), (i, 0, cp.NewBoolVar(f"a_{robot}_{t.id}_0"))]
            for j, u in enumerate(mine, 1):
                if i == j:
                    continue
                lit = cp.NewBoolVar(f"a_{robot}_{t.id}_{u.id}")
                drive = travel_ticks(m, robot, m.task_end(t), m.task_start(u))
                cp.Add(self.start[u.id] >= self.end[t.id] + drive).OnlyEnforceIf(lit)
                if en is not None:
                    en.arc(lit, robot, t, u)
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

    def done(self, solver: cp_model.CpSolver) -> list[Task]:
        return [t for t in self.m.tasks if solver.BooleanValue(self.pres[t.id])]

    def decode(self, solver: cp_model.CpSolver) -> tuple[Scheduled, ...]:
        """The tasks done (a skipped optional task is not in the schedule), by start time."""
        times = {t.id: (solver.Value(self.start[t.id]), solver.Value(self.end[t.id]))
                 for t in self.done(solver)}
        if self.classes is not None:
            crew = _assign_classes(self.m, times)
        else:
            crew = {t.id: tuple(r for r in self.m.robot_by_id
                                if (t.id, r) in self.present
                                and solver.BooleanValue(self.present[(t.id, r)]))
                    for t in self.done(solver)}
        order = sorted(self.done(solver), key=lambda t: (times[t.id], t.id))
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


def solve(mission: Mission, seconds: float = 30.0, workers: int = 2,
          objective: str = "makespan") -> Solution:
    """The optimal schedule (by `objective`, one of OBJECTIVES) CP-SAT finds within `seconds`
    with `workers` threads. `bound` is the proven bound of the objective: the makespan's
    (seconds), or for `value` the value's. Raises Unsolvable for a mission the model does not
    cover."""
    check_supported(mission)
    t0 = time.perf_counter()
    model = _Model(mission, objective)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = seconds
    solver.parameters.num_workers = workers
    status = STATUS[solver.Solve(model.cp)]
    wall = round(time.perf_counter() - t0, 3)
    if status not in ("optimal", "feasible"):
        return Solution(status, None, None, wall, (), objective)
    done = model.done(solver)
    value = sum(t.value for t in done if t.optional)
    recharges = sum(1 for t in done if t.type == "recharge")
    makespan = solver.Value(model.makespan) / SCALE
    if objective == "makespan":
        bound = solver.BestObjectiveBound() / SCALE
    else:  # (the value part of the weighted bound)
        bound = math.floor(solver.BestObjectiveBound() / model.weights[0] + 1e-9) / VALUE_SCALE
        bound = max(bound, value)
    return Solution(status, makespan, bound, wall, model.decode(solver), objective,
                    round(value, 6), recharges)

"""Battery levels in `muster solve` (RETIRE §3.4 constraints (9)-(11)): per robot an energy
level at the start and at the end of each task it may take, linked along its circuit.

The rates are the world's (`world.battery`, `missions.model.Battery`): `move` per metre driven
(to a task and within it), `work` per second on a task, and a recharge docks at its charger
until the battery is full (as the world and `muster sim` end one), at the charger's rate or the
type's own. Every robot starts full. Levels stay in [0, capacity] (the paper's beta_min = 0).
`idle` drain is not modelled: a mission whose robots drain idle and that has recharge tasks is
refused; without recharge tasks its batteries are left out of the model (`modelled`), as muster
solve did before it modelled batteries: the schedule then ignores energy, as the
warehouse's 600-unit grippers allow in practice. (`muster sim`'s kinematic world drains only with distance, so the model is the
stricter of the two.)

Energy is an integer: EUNIT per energy unit; consumption is rounded up, charging down, so a
decoded schedule never counts on more energy than muster's rules give.
"""

from __future__ import annotations

import math

from ortools.sat.python import cp_model

from missions.model import Mission, Point, Task, distance
from missions.timing import execution_time, work_distance

EUNIT = 1000  # integer energy steps per energy unit
TICKS_PER_SECOND = 100  # (solve_model.SCALE; imported there, repeated here to avoid a cycle)


def metres(mission: Mission, a: Point, b: Point) -> float:
    return 0.0 if mission.zero_travel else distance(a, b)


def charge_rate(mission: Mission, task: Task, robot: str) -> float:
    """Energy per second docked for `task` (a recharge): the charger's rate, else the type's."""
    charger = mission.arena.charger(task.target)
    return charger.rate if charger.rate > 0 else mission.robot_type(robot).battery.charge


def full_charge_seconds(mission: Mission, task: Task, robot: str) -> float:
    return mission.robot_type(robot).battery.capacity / max(charge_rate(mission, task, robot),
                                                            1e-9)


def matters(mission: Mission) -> bool:
    """Whether batteries can constrain a schedule: a recharge task exists, or some robot doing
    every task it can (with the longest drive to each) would use more than its capacity."""
    if any(t.type == "recharge" for t in mission.tasks):
        return True
    diag = math.hypot(mission.arena.width, mission.arena.height)
    for r in mission.robots:
        rt = mission.robot_type(r.id)
        b = rt.battery
        mine = [t for t in mission.tasks if any(rt.has_all(role.caps) for role in t.roles)]
        use = sum(b.move * (metres(mission, (0, 0), (diag, 0)) + work_distance(mission, t))
                  + b.work * execution_time(mission, t, min(
                      x.speed for x in mission.robot_types.values())) for t in mine)
        if use > b.capacity:
            return True
    return False


def drains_idle(mission: Mission) -> bool:
    return any(rt.battery.idle > 0 for rt in mission.robot_types.values())


def modelled(mission: Mission) -> bool:
    """Whether the model (and the schedule checker) count energy: batteries can matter, and
    no robot drains idle (a mission with recharges whose robots drain idle is refused)."""
    return matters(mission) and not drains_idle(mission)


class Energy:
    """The energy variables of one model; `task` and `arc` are called while routes are built."""

    def __init__(self, cp: cp_model.CpModel, mission: Mission) -> None:
        self.cp, self.m = cp, mission
        self.level_in: dict[tuple[str, str], cp_model.IntVar] = {}
        self.level_out: dict[tuple[str, str], cp_model.IntVar] = {}

    def cap(self, robot: str) -> int:
        return math.floor(self.m.robot_type(robot).battery.capacity * EUNIT + 1e-9)

    def task(self, t: Task, robot: str, present: cp_model.IntVar, dur: cp_model.IntVar) -> None:
        """Levels for `robot` on `t`: a recharge fills up (and lasts until full), any other task
        uses its work distance and its duration's work."""
        cp, cap, key = self.cp, self.cap(robot), (t.id, robot)
        e_in = self.level_in[key] = cp.NewIntVar(0, cap, f"ein_{t.id}_{robot}")
        e_out = self.level_out[key] = cp.NewIntVar(0, cap, f"eout_{t.id}_{robot}")
        b = self.m.robot_type(robot).battery
        if t.type == "recharge":
            per_tick = math.floor(charge_rate(self.m, t, robot) * EUNIT / TICKS_PER_SECOND
                                  + 1e-9)
            cp.Add(e_out == cap).OnlyEnforceIf(present)
            cp.Add(dur * max(per_tick, 1) >= cap - e_in).OnlyEnforceIf(present)
            return
        drive = math.ceil(b.move * work_distance(self.m, t) * EUNIT - 1e-9)
        per_tick = math.ceil(b.work * EUNIT / TICKS_PER_SECOND - 1e-9)
        cp.Add(e_out == e_in - drive - per_tick * dur).OnlyEnforceIf(present)

    def arc(self, lit: cp_model.IntVar, robot: str, came_from: Task | None, to: Task) -> None:
        """Driving from the end of `came_from` (None: the start pose, full) to `to`."""
        m = self.m
        a = m.robot_by_id[robot].pose[:2] if came_from is None else m.task_end(came_from)
        use = math.ceil(m.robot_type(robot).battery.move * metres(m, a, m.task_start(to))
                        * EUNIT - 1e-9)
        before = self.cap(robot) if came_from is None else self.level_out[(came_from.id, robot)]
        self.cp.Add(self.level_in[(to.id, robot)] == before - use).OnlyEnforceIf(lit)

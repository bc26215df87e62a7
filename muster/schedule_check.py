"""Is a centralized schedule valid by muster's own rules? (`muster solve`'s results pass here in
the tests; `planned` will dispatch only such schedules.)

The rules: every task once; each after its dependencies; its robots exist, are distinct and fill
its roles (a robot one role, each with every capability it needs); it lasts what
`missions.timing.execution_time` gives for its slowest member; inside its window; no robot in
two tasks at once, and between two consecutive tasks of a robot (and before its first, from its
start pose) at least the drive `agent.costs.travel_time` says. Optional tasks may be missing;
one that is there has its dependencies there too, and one that serves another ends before that
one starts. Tasks sharing a party never overlap (nor the task a party's task serves, with the
other tasks of that party). When batteries are modelled (`muster.solve_energy.modelled`), each robot's
energy, replayed from full along its tasks, never drops below 0, and a recharge lasts at least
until the robot is full.

Times are compared with TOLERANCE: the solver works in ticks of 1/SCALE s, rounded up.
"""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx

from agent.costs import travel_time
from missions.model import Mission, Task
from missions.timing import execution_time, work_distance

from . import solve_energy
from .solve_model import SCALE, Scheduled

TOLERANCE = 1.0 / SCALE + 1e-9  # s: one tick of rounding up


def fills_roles(mission: Mission, task: Task, robots: Sequence[str]) -> bool:
    """Whether `robots` can be matched to `task`'s role slots, one slot each, all filled."""
    g = nx.Graph()
    slots = [(k, n) for k, role in enumerate(task.roles) for n in range(role.count)]
    if len(robots) != len(slots):
        return False
    g.add_nodes_from(("r", r) for r in robots)
    for k, n in slots:
        g.add_node(("s", k, n))
        for r in robots:
            if mission.robot_type(r).has_all(task.roles[k].caps):
                g.add_edge(("r", r), ("s", k, n))
    match = nx.bipartite.hopcroft_karp_matching(g, top_nodes=[("r", r) for r in robots])
    return len(match) // 2 == len(slots)


def _task_problems(mission: Mission, s: Scheduled, by_task: dict[str, Scheduled]) -> list[str]:
    t = mission.task_by_id[s.task]
    out = []
    unknown = [r for r in s.robots if r not in mission.robot_by_id]
    if unknown:
        return [f"{t.id}: unknown robots {unknown}"]
    if len(set(s.robots)) != len(s.robots):
        out.append(f"{t.id}: a robot is named twice in {list(s.robots)}")
    elif not fills_roles(mission, t, s.robots):
        out.append(f"{t.id}: robots {list(s.robots)} do not fill its roles")
    for d in t.deps:
        if d not in by_task:
            out.append(f"{t.id}: its dependency {d} is not scheduled")
        elif s.start < by_task[d].end - TOLERANCE:
            out.append(f"{t.id}: starts at {s.start:g} before its dependency {d} ends "
                       f"({by_task[d].end:g})")
    if t.serves and (t.serves not in by_task
                     or by_task[t.serves].start < s.end - TOLERANCE):
        out.append(f"{t.id}: serves {t.serves}, which does not start after it ends")
    if s.robots and t.type != "recharge":  # (a recharge lasts until full: _energy_problems)
        need = execution_time(mission, t, min(mission.robot_type(r).speed for r in s.robots))
        if abs((s.end - s.start) - need) > TOLERANCE:
            out.append(f"{t.id}: lasts {s.end - s.start:g} s, its execution takes {need:g} s")
    if t.window is not None and (s.start < t.window[0] - TOLERANCE
                                 or s.end > t.window[1] + TOLERANCE):
        out.append(f"{t.id}: [{s.start:g}, {s.end:g}] outside its window {list(t.window)}")
    return out


def _robot_problems(mission: Mission, robot: str, mine: list[Scheduled]) -> list[str]:
    rtype = mission.robot_type(robot)
    at, free, last = mission.robot_by_id[robot].pose[:2], 0.0, "its start pose"
    out = []
    for s in sorted(mine, key=lambda s: (s.start, s.end)):
        t = mission.task_by_id[s.task]
        if s.start < free - TOLERANCE:
            out.append(f"{robot}: in two tasks at once ({last} and {t.id})")
        else:
            drive = travel_time(mission, rtype, at, mission.task_start(t))
            if s.start < free + drive - TOLERANCE:
                out.append(f"{robot}: cannot drive from {last} to {t.id} in "
                           f"{s.start - free:g} s (needs {drive:g} s)")
        at, free, last = mission.task_end(t), max(free, s.end), t.id
    return out


def _energy_problems(mission: Mission, robot: str, mine: list[Scheduled]) -> list[str]:
    b = mission.robot_type(robot).battery
    level, at, out = b.capacity, mission.robot_by_id[robot].pose[:2], []
    for s in sorted(mine, key=lambda s: (s.start, s.end)):
        t = mission.task_by_id[s.task]
        level -= b.move * solve_energy.metres(mission, at, mission.task_start(t))
        if t.type == "recharge":
            need = (b.capacity - level) / solve_energy.charge_rate(mission, t, robot)
            if s.end - s.start < need - TOLERANCE:
                out.append(f"{robot}: recharge {t.id} lasts {s.end - s.start:g} s, filling "
                           f"up takes {need:g} s")
            level = b.capacity
        else:
            level -= b.move * work_distance(mission, t) + b.work * (s.end - s.start)
        if level < -1e-6:
            out.append(f"{robot}: battery empty ({level:g}) by the end of {t.id}")
            break
        at = mission.task_end(t)
    return out


def _party_problems(mission: Mission, schedule: Sequence[Scheduled]) -> list[str]:
    by_task = {s.task: s for s in schedule}
    busy: dict[str, list[tuple[float, float, str]]] = {}
    for s in schedule:
        t = mission.task_by_id[s.task]
        for p in t.parties:
            busy.setdefault(p, []).append((s.start, s.end, t.id))
            if t.serves in by_task:
                g = by_task[t.serves]
                busy[p].append((g.start, g.end, f"{g.task} (served by {t.id})"))
    out = []
    for p, spans in busy.items():
        spans.sort()
        for (s0, e0, a), (s1, _, b) in zip(spans, spans[1:]):
            if s1 < e0 - TOLERANCE:
                out.append(f"party {p}: in {a} and {b} at once")
    return out


def check_schedule(mission: Mission, schedule: Sequence[Scheduled]) -> list[str]:
    """Every rule `schedule` breaks, one line each ([] when it is valid)."""
    by_task = {s.task: s for s in schedule}
    out = [f"{t.id}: not scheduled" for t in mission.tasks
           if t.id not in by_task and not t.optional]
    out += [f"{s.task}: scheduled {n} times" for s in by_task.values()
            if (n := sum(1 for x in schedule if x.task == s.task)) > 1]
    out += [f"{s.task}: no such task" for s in schedule if s.task not in mission.task_by_id]
    for s in schedule:
        if s.task in mission.task_by_id:
            out += _task_problems(mission, s, by_task)
    battery = solve_energy.modelled(mission)
    for r in mission.robots:
        mine = [s for s in schedule if r.id in s.robots and s.task in mission.task_by_id]
        out += _robot_problems(mission, r.id, mine)
        if battery:
            out += _energy_problems(mission, r.id, mine)
    return out + _party_problems(mission, [s for s in schedule if s.task in mission.task_by_id])

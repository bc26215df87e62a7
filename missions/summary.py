"""What `muster mission show` prints, as plain data: tasks, DAG shape, critical path, fleet.

Estimated task times are rough and travel-free at the start (where the coalition comes from is
not known before allocation): dwell = its duration; inspect = path over its points at the
slowest capable speed plus the time at each point; push/carry/board = the object's way to the
target zone's centre at the slowest capable speed; recharge = a full charge.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import networkx as nx

from .model import TASK_TYPES, Mission, Task, distance


@dataclass(frozen=True)
class CapabilityRow:
    capability: str
    robots: int  # robots of the fleet that have it (rating > 0)
    ratings: dict[str, float]  # robot type -> rating, for types in the fleet that have it


@dataclass(frozen=True)
class TypeRow:
    type: str
    count: int
    robots: tuple[str, ...]
    speed: float
    force: float
    capabilities: dict[str, float]


@dataclass(frozen=True)
class Summary:
    mission: str
    name: str
    source: str
    zero_travel: bool
    arena: tuple[float, float]
    tasks_by_type: dict[str, int]
    depth: int  # tasks on the longest dependency chain
    width: int  # most tasks sharing one depth level
    critical_path: tuple[str, ...]  # task ids, first to last
    critical_time: float  # sum of their estimated times (seconds)
    total_work: float  # sum of estimated times x robots needed (robot-seconds)
    capabilities: tuple[CapabilityRow, ...]
    types: tuple[TypeRow, ...]
    reqno: dict[int, int]  # robots needed -> number of tasks
    roles: dict[int, int]  # roles per task -> number of tasks


def estimate(m: Mission, t: Task) -> float:
    """Rough execution time of `t` in seconds (module docstring)."""
    if t.type == "dwell":
        return t.duration
    speed = _slowest(m, t)
    if t.type == "inspect":
        path = sum(distance(a, b) for a, b in zip(t.points, t.points[1:]))
        return path / speed + t.duration * len(t.points)
    if t.type == "recharge":
        charger = m.arena.charger(t.target)
        times = [rt.battery.capacity / (charger.rate or rt.battery.charge or 1.0)
                 for rt in _capable_types(m, t)]
        return max(times, default=0.0)
    return distance(m.task_start(t), m.task_end(t)) / speed


def _capable_types(m: Mission, t: Task) -> list:
    fleet = {r.type for r in m.robots}
    return [m.robot_types[n] for n in fleet
            if any(m.robot_types[n].has_all(role.caps) for role in t.roles)]


def _slowest(m: Mission, t: Task) -> float:
    return min((rt.speed for rt in _capable_types(m, t)), default=1.0) or 1.0


def summarize(m: Mission) -> Summary:
    g = nx.DiGraph()
    g.add_nodes_from(t.id for t in m.tasks)
    g.add_edges_from((d, t.id) for t in m.tasks for d in t.deps)
    est = {t.id: estimate(m, t) for t in m.tasks}
    level: dict[str, int] = {}
    finish: dict[str, float] = {}
    best_pred: dict[str, str | None] = {}
    for tid in nx.topological_sort(g):
        preds = list(g.predecessors(tid))
        level[tid] = 1 + max((level[p] for p in preds), default=0)
        best = max(preds, key=lambda p: finish[p], default=None)
        best_pred[tid] = best
        finish[tid] = est[tid] + (finish[best] if best else 0.0)
    end = max(finish, key=lambda k: finish[k], default=None)
    path: list[str] = []
    while end is not None:
        path.append(end)
        end = best_pred[end]
    by_type = Counter(t.type for t in m.tasks)
    return Summary(
        mission=m.id, name=m.name, source=m.source, zero_travel=m.zero_travel,
        arena=(m.arena.width, m.arena.height),
        tasks_by_type={k: by_type[k] for k in TASK_TYPES if by_type[k]},
        depth=max(level.values(), default=0),
        width=max(Counter(level.values()).values(), default=0),
        critical_path=tuple(reversed(path)),
        critical_time=sum(est[t] for t in path),
        total_work=sum(est[t.id] * t.reqno for t in m.tasks),
        capabilities=_capabilities(m), types=_types(m),
        reqno=dict(sorted(Counter(t.reqno for t in m.tasks).items())),
        roles=dict(sorted(Counter(len(t.roles) for t in m.tasks).items())))


def _types(m: Mission) -> tuple[TypeRow, ...]:
    rows = []
    for name, rt in m.robot_types.items():
        ids = tuple(r.id for r in m.robots if r.type == name)
        rows.append(TypeRow(name, len(ids), ids, rt.speed, rt.force, dict(rt.capabilities)))
    return tuple(rows)


def _capabilities(m: Mission) -> tuple[CapabilityRow, ...]:
    counts = Counter(r.type for r in m.robots)
    caps: dict[str, dict[str, float]] = {}
    for name, rt in m.robot_types.items():
        for cap in rt.capabilities:
            if rt.has(cap) and counts[name]:
                caps.setdefault(cap, {})[name] = rt.capabilities[cap]
    return tuple(CapabilityRow(cap, sum(counts[t] for t in ratings), ratings)
                 for cap, ratings in sorted(caps.items()))


def id_range(ids: tuple[str, ...], limit: int = 6) -> str:
    """`r1, r2, r3` or, for long lists, `r1 … r40 (40)`."""
    if len(ids) <= limit:
        return ", ".join(ids)
    return f"{ids[0]} … {ids[-1]} ({len(ids)})"

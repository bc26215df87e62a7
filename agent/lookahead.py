"""The look-ahead that gives a DPTSS rough schedule its estimated start and completion times.

File 000 orders a robot's rough schedule by estimated task completion times but leaves the
estimator open ("computationally cheap methods"). We estimate them by scheduling every eligible
task of the mission from the robot's current beliefs:

- `pool` mode (zero-travel missions, robots of one type interchangeable): a serial schedule over
  robot pools with forward-backward improvement (agent.sgs);
- `robots` mode (missions with travel): a list schedule that picks, per role, the robots that can
  reach the task first, from where the world last saw each finish a task (its start pose before
  that; a task in execution: its end) and when.

The inputs are only shared, physical beliefs (achievements and starts with the world's
timestamps, coalitions, robots alive, penalties, those places), and the random seed derives
from them, so robots that believe the same things compute the same schedule. Results are
memoised on everything a plan reads, so the cores of one process share a plan only when each
would have computed it.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import random
from bisect import bisect_right, insort
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property
from itertools import accumulate

from missions.model import Mission, Point, Task

from .beliefs import Beliefs
from .classify import Classifier
from .coalition import robot_sort_key
from .costs import FAILURE_PENALTY, execution_time
from .mission_memo import MissionMemo
from .sgs import Job, Problem, critical_path_bound
from .sgs_ga import search

MEMO_SIZE = 512


@dataclass(frozen=True)
class PlannedTask:
    task: str
    start: float
    finish: float
    members: tuple[str, ...] = ()  # robots mode: the robots that would do it
    pools: tuple[tuple[str, int], ...] = ()  # pool mode: robots needed per type


_plan_serials = itertools.count()


@dataclass(frozen=True)
class Plan:
    made_at: float
    mode: str  # "pool" | "robots"
    tasks: dict[str, PlannedTask]
    makespan: float
    order: tuple[str, ...]  # rough schedule: ascending estimated start, then completion
    alive: frozenset[str]
    # Unique in the process, unlike id() once plans are freed: what memos of plans key on.
    serial: int = field(default_factory=lambda: next(_plan_serials), compare=False)

    @cached_property
    def _starts(self) -> tuple[float, ...]:
        return tuple(sorted(pt.start for pt in self.tasks.values()))

    @cached_property
    def _finishes(self) -> tuple[float, ...]:
        return tuple(sorted(pt.finish for pt in self.tasks.values()))

    def next_start(self, after: float) -> float | None:
        """The first planned start strictly after `after`."""
        i = bisect_right(self._starts, after)
        return self._starts[i] if i < len(self._starts) else None

    def next_finish(self, after: float) -> float | None:
        """The first planned completion strictly after `after`."""
        i = bisect_right(self._finishes, after)
        return self._finishes[i] if i < len(self._finishes) else None

    def rank(self, task_id: str) -> int:
        try:
            return self.order.index(task_id)
        except ValueError:
            return len(self.order)


@dataclass(frozen=True)
class FixedTask:
    """A task a coalition owns: it keeps its robots until its estimated end."""

    task: str
    end: float
    members: tuple[str, ...]


# Plans by their inputs, per mission object: the cores of one process (muster sim) share them.
_memo = MissionMemo(OrderedDict)


def estimated_end(b: Beliefs, task_id: str, members: tuple[str, ...], now: float) -> float:
    """When a task in execution should end. Past its nominal end, assume a tenth more."""
    ts = b.tasks[task_id]
    m = b.mission
    speed = min((m.robot_type(r).speed for r in members), default=1.0)
    dur = execution_time(m, ts.task, speed)
    if ts.started_at < 0:
        return now + dur
    end = ts.started_at + dur
    return end if end > now + 1e-9 else now + max(0.1 * dur, 0.05)


def fixed_tasks(b: Beliefs, now: float) -> list[FixedTask]:
    """Tasks the world reports started and not yet achieved: they keep their robots until their
    estimated end. Only world facts (shared by every robot) decide what is fixed."""
    return [_fixed(b, tid, now) for tid, ts in b.tasks.items()
            if not ts.achieved and ts.started_at >= 0]


def fixed_task_of(b: Beliefs, robot: str, now: float) -> FixedTask | None:
    """The first of `fixed_tasks` that holds `robot` (without building the whole list)."""
    if robot not in b.alive:
        return None
    for tid, ts in b.tasks.items():
        if not ts.achieved and ts.started_at >= 0 and robot in ts.world_robots:
            return _fixed(b, tid, now)
    return None


def _fixed(b: Beliefs, task_id: str, now: float) -> FixedTask:
    members = tuple(sorted((r for r in b.tasks[task_id].world_robots if r in b.alive),
                           key=robot_sort_key))
    return FixedTask(task_id, estimated_end(b, task_id, members, now), members)


def plan_inputs(b: Beliefs, cls: Classifier, t0: float, fixed: list[FixedTask]) -> tuple:
    """The shared beliefs a plan depends on (memo key and seed source); `fixed` is
    `fixed_tasks(b, t0)`."""
    achieved = tuple(sorted(t for t, s in b.tasks.items() if s.achieved))
    held = tuple(sorted((f.task, round(f.end, 6), f.members) for f in fixed))
    free = tuple(sorted(t for t in cls.eligible_for_plan()))
    alive = tuple(sorted(b.alive))
    return (b.mission.id, round(t0, 6), achieved, held, free, alive)


def robot_inputs(b: Beliefs) -> tuple:
    """What a robots-mode plan reads besides `plan_inputs`: where each robot alive is taken to
    be (`PeerView.anchor`), and who failed which task. A plan from other places or penalties
    is another robot's plan, not this one's (in `muster up` each process plans alone)."""
    peers = b.peers
    where = tuple((r, peers[r].anchor) for r in sorted(b.alive))
    failed = tuple(sorted((t, tuple(sorted(s.penalized))) for t, s in b.tasks.items()
                          if s.penalized))
    return where, failed


def make_plan(b: Beliefs, cls: Classifier, t0: float, passes: int) -> Plan:
    """The plan from these beliefs: memoised on everything it reads (the mission object, by
    `_memo`, its durations and roles; the shared beliefs; in robots mode the positions and
    penalties), so the cores of one process share a plan only when each would compute it."""
    fixed = fixed_tasks(b, t0)
    shared = plan_inputs(b, cls, t0, fixed) + (passes,)
    key = shared if b.mission.zero_travel else shared + robot_inputs(b)
    memo: OrderedDict[tuple, Plan] = _memo.of(b.mission)
    hit = memo.get(key)
    if hit is not None:
        memo.move_to_end(key)
        return hit
    plan = _compute(b, cls, t0, passes, fixed, shared)
    memo[key] = plan
    if len(memo) > MEMO_SIZE:
        memo.popitem(last=False)
    return plan


def compute_plan(b: Beliefs, cls: Classifier, t0: float, passes: int) -> Plan:
    """The plan `make_plan` gives, computed afresh (no memo): what tests compare it with."""
    fixed = fixed_tasks(b, t0)
    return _compute(b, cls, t0, passes, fixed, plan_inputs(b, cls, t0, fixed) + (passes,))


def _compute(b: Beliefs, cls: Classifier, t0: float, passes: int, fixed: list[FixedTask],
             shared: tuple) -> Plan:
    # The seed derives from the shared beliefs only, so that robots that agree on them draw
    # the same improvement passes.
    seed = int.from_bytes(hashlib.blake2b(repr(shared).encode(), digest_size=8).digest(), "big")
    if b.mission.zero_travel:
        return _pool_plan(b, cls, t0, passes, seed, fixed)
    return _robot_plan(b, cls, t0, passes, seed, fixed)


# ------------------------------------------------------------------------------- pool mode


def _pool_demand(m: Mission, task: Task, caps: dict[str, int]) -> list[tuple[str, int]]:
    """Robots needed per type: each role draws on the types that can fill it, largest first."""
    need: dict[str, int] = {}
    left = dict(caps)
    for role in task.roles:
        n = role.count
        types = sorted((t for t, rt in m.robot_types.items() if rt.has_all(role.caps)),
                       key=lambda t: (-left.get(t, 0), t))
        for t in types:
            take = min(n, left.get(t, 0))
            if take > 0:
                need[t] = need.get(t, 0) + take
                left[t] -= take
                n -= take
            if n == 0:
                break
        if n > 0:  # not fillable from the alive pools: let the SGS report it infeasible
            t = types[0] if types else next(iter(caps))
            need[t] = need.get(t, 0) + n
    return sorted(need.items())


def _pool_plan(b: Beliefs, cls: Classifier, t0: float, passes: int, seed: int,
               fixed: list[FixedTask]) -> Plan:
    m = b.mission
    types = sorted(m.robot_types)
    pool_of = {t: i for i, t in enumerate(types)}
    caps_by_type = {t: 0 for t in types}
    for r in b.alive:
        caps_by_type[m.robot_by_id[r].type] += 1
    fixed_end = {f.task: f.end for f in fixed}
    res = []
    for f in fixed:  # a started task holds what its roles need (not which robots)
        need = _pool_demand(m, b.tasks[f.task].task, caps_by_type)
        res.append((t0, f.end, tuple(sorted((pool_of[t], n) for t, n in need))))
    ids = sorted(cls.eligible_for_plan())
    index = {t: i for i, t in enumerate(ids)}
    jobs = []
    pools_of_task = {}
    for tid in ids:
        task = b.tasks[tid].task
        need = _pool_demand(m, task, caps_by_type)
        pools_of_task[tid] = tuple(need)
        release = t0
        if task.window is not None:
            release = max(release, task.window[0])
        preds = []
        for d in task.deps:
            if d in index:
                preds.append(index[d])
            elif d in fixed_end:
                release = max(release, fixed_end[d])
        jobs.append(Job(execution_time(m, task, 1.0), tuple((pool_of[t], n) for t, n in need),
                        tuple(preds), release))
    prob = Problem(tuple(jobs), tuple(caps_by_type[t] for t in types), t0, tuple(res))
    starts, ms = search(prob, passes, seed, lower_bound=critical_path_bound(prob))
    planned = {tid: PlannedTask(tid, starts[i], starts[i] + jobs[i].dur, (), pools_of_task[tid])
               for tid, i in index.items()}
    order = tuple(sorted(planned, key=lambda t: (planned[t].start, planned[t].finish, t)))
    return Plan(t0, "pool", planned, ms, order, frozenset(b.alive))


# ------------------------------------------------------------------------------ robots mode


@dataclass
class _Slot:
    robot: str
    free_at: float
    pos: Point


def _robot_plan(b: Beliefs, cls: Classifier, t0: float, passes: int, seed: int,
                fixed: list[FixedTask]) -> Plan:
    m = b.mission
    ids = sorted(cls.eligible_for_plan())
    tasks = {t: b.tasks[t].task for t in ids}
    base = _base_slots(b, t0, fixed)
    fixed_end = {f.task: f.end for f in fixed}
    prio = _latest_finish(m, tasks, fixed_end, t0)
    rng = random.Random(seed)
    graph = _Graph(tasks)
    table = _PlanTable(m, b, tasks, tuple(base))
    best: tuple[float, float, dict[str, tuple]] | None = None
    for p in range(max(1, min(passes, 12)) if ids else 1):
        order = _activity_order(graph, prio, rng if p else None)
        planned = _list_schedule(table, order, base, fixed_end, t0)
        ms = max([t0] + [pt[1] for pt in planned.values()] + list(fixed_end.values()))
        total = sum(pt[1] for pt in planned.values())
        if best is None or (ms, total) < (best[0], best[1]):
            best = (ms, total, planned)
    assert best is not None
    planned = {tid: PlannedTask(tid, start, finish, members)
               for tid, (start, finish, members) in best[2].items()}
    order = tuple(sorted(planned, key=lambda t: (planned[t].start, planned[t].finish, t)))
    return Plan(t0, "robots", planned, best[0], order, frozenset(b.alive))


def _base_slots(b: Beliefs, t0: float, fixed: list[FixedTask]) -> dict[str, _Slot]:
    m = b.mission
    slots = {r: _Slot(r, t0, b.peers[r].anchor) for r in b.alive}
    for f in fixed:
        end_pos = m.task_end(b.tasks[f.task].task)
        for r in f.members:
            if r in slots:
                slots[r] = _Slot(r, max(slots[r].free_at, f.end), end_pos)
    return slots


def _latest_finish(m: Mission, tasks: dict[str, Task], fixed_end: dict[str, float],
                   t0: float) -> dict[str, float]:
    """LFT over the precedence graph with nominal execution times (travel left out)."""
    dur = {t: execution_time(m, task, 1.0) for t, task in tasks.items()}
    succ: dict[str, list[str]] = {t: [] for t in tasks}
    for t, task in tasks.items():
        for d in task.deps:
            if d in succ:
                succ[d].append(t)
    horizon = t0 + sum(dur.values()) + 1.0
    lft: dict[str, float] = {}

    def visit(t: str) -> float:
        if t not in lft:
            lft[t] = min([horizon] + [visit(s) - dur[s] for s in succ[t]])
        return lft[t]

    for t in tasks:
        visit(t)
    return lft


class _Graph:
    """The precedence among the tasks being planned (the same for every pass of a plan)."""

    def __init__(self, tasks: dict[str, Task]):
        self.pending0 = {t: sum(1 for d in task.deps if d in tasks) for t, task in tasks.items()}
        self.succ: dict[str, list[str]] = {t: [] for t in tasks}
        for t, task in tasks.items():
            for d in task.deps:
                if d in self.succ:
                    self.succ[d].append(t)
        self.roots = sorted(t for t, n in self.pending0.items() if n == 0)


def _activity_order(graph: _Graph, prio: dict[str, float],
                    rng: random.Random | None) -> list[str]:
    """A topological order: by latest finish (rng None), or drawn with weights favouring it."""
    pending = dict(graph.pending0)
    succ = graph.succ
    eligible = list(graph.roots)  # kept sorted
    out = []
    while eligible:
        if rng is None:
            pick = min(eligible, key=lambda t: (prio[t], t))
        else:  # rng.choices(eligible, weights), spelled out: half the time, the same draws
            p = [prio[t] for t in eligible]
            worst = max(p)
            cum = list(accumulate([worst - x + 1.0 for x in p]))
            pick = eligible[bisect_right(cum, rng.random() * (cum[-1] + 0.0), 0, len(cum) - 1)]
        eligible.remove(pick)
        out.append(pick)
        for s in succ[pick]:
            pending[s] -= 1
            if pending[s] == 0:
                insort(eligible, s)
    return out


class _PlanTable:
    """What every pass of one plan needs about each task and robot, worked out once: where a
    task starts and ends, its nominal duration per coalition speed, its roles scarcest first
    with the robots able to fill each, who failed it; each robot's speed and sort key."""

    def __init__(self, m: Mission, b: Beliefs, tasks: dict[str, Task], robots: tuple[str, ...]):
        self.m, self.tasks = m, tasks
        self.zero = m.zero_travel
        self.speed = {r: max(m.robot_type(r).speed, 1e-6) for r in robots}
        self.type_speed = {r: m.robot_type(r).speed for r in robots}
        self.key = {r: robot_sort_key(r) for r in robots}
        self.start = {t: m.task_start(task) for t, task in tasks.items()}
        self.end = {t: m.task_end(task) for t, task in tasks.items()}
        self.penalized = {t: b.tasks[t].penalized for t in tasks}
        self._durations: dict[tuple[str, float], float] = {}
        by_caps: dict[tuple[str, ...], tuple[str, ...]] = {}

        def capable(caps: tuple[str, ...]) -> tuple[str, ...]:
            got = by_caps.get(caps)
            if got is None:
                got = by_caps[caps] = tuple(r for r in robots if m.robot_type(r).has_all(caps))
            return got

        # per task: (role count, robots able to fill it) per role, scarcest role first
        self.roles: dict[str, list[tuple[int, tuple[str, ...]]]] = {}
        for t, task in tasks.items():
            order = sorted(range(len(task.roles)), key=lambda i: len(capable(task.roles[i].caps)))
            self.roles[t] = [(task.roles[i].count, capable(task.roles[i].caps)) for i in order]

    def duration(self, tid: str, speed: float) -> float:
        got = self._durations.get((tid, speed))
        if got is None:
            got = self._durations[(tid, speed)] = execution_time(self.m, self.tasks[tid], speed)
        return got


def _list_schedule(table: _PlanTable, order: list[str], base: dict[str, _Slot],
                   fixed_end: dict[str, float], t0: float) -> dict[str, tuple]:
    """Serial list schedule in `order`: task -> (start, finish, members)."""
    free_at = {r: s.free_at for r, s in base.items()}
    pos = {r: s.pos for r, s in base.items()}
    finish: dict[str, float] = {}
    planned: dict[str, tuple] = {}
    tasks = table.tasks
    for tid in order:
        task = tasks[tid]
        es = t0 if task.window is None else max(t0, task.window[0])
        for d in task.deps:
            es = max(es, finish.get(d, fixed_end.get(d, t0)))
        chosen = _choose_members(table, tid, free_at, pos)
        if chosen is None:
            continue
        start = max([es] + [a for _, a in chosen])
        members = tuple(r for r, _ in chosen)
        speed = min(table.type_speed[r] for r in members)
        end = start + table.duration(tid, speed)
        finish[tid] = end
        planned[tid] = (start, end, members)
        end_pos = table.end[tid]
        for r in members:
            free_at[r] = end
            pos[r] = end_pos
    return planned


def _choose_members(table: _PlanTable, tid: str, free_at: dict[str, float],
                    pos: dict[str, Point]) -> list[tuple[str, float]] | None:
    """Per role (scarcest first), the robots that can be at the task's start soonest (ties:
    robot order)."""
    sx, sy = table.start[tid]
    penalized = table.penalized[tid]
    zero = table.zero
    speed, key = table.speed, table.key
    hypot = math.hypot
    used: set[str] = set()
    chosen: list[tuple[str, float]] = []
    for count, able in table.roles[tid]:
        cands = []
        for r in able:
            if r in used:
                continue
            if zero:
                arrive = free_at[r] + 0.0
            else:
                px, py = pos[r]
                arrive = free_at[r] + hypot(px - sx, py - sy) / speed[r]
            # A robot that failed this task comes after every other, but when it is the only
            # one left it is planned for its real arrival, not FAILURE_PENALTY later (the team
            # waited that long for it before).
            rank = arrive + FAILURE_PENALTY if r in penalized else arrive
            cands.append((rank, key[r], arrive, r))
        if len(cands) < count:
            return None
        # most roles want one robot: the least candidate, without sorting them all
        for _, _, arrive, r in ([min(cands)] if count == 1 else sorted(cands)[:count]):
            used.add(r)
            chosen.append((r, arrive))
    return chosen

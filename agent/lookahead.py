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
import random
from bisect import bisect_right
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property

from missions.model import Mission, Point, Task

from .beliefs import Beliefs
from .classify import Classifier
from .coalition import robot_sort_key
from .costs import execution_time
from .list_schedule import Graph, PlanTable, activity_order, list_schedule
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
    achieved = b.achieved_ids()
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
    graph = Graph(tasks)
    table = PlanTable(m, b, tasks, tuple(base))
    best: tuple[float, float, dict[str, tuple]] | None = None
    for p in range(max(1, min(passes, 12)) if ids else 1):
        order = activity_order(graph, prio, rng if p else None)
        planned = list_schedule(table, order, base, fixed_end, t0)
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

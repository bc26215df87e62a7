"""The list schedule behind a robots-mode look-ahead (agent.lookahead): the tasks in a
topological order, each given, per role, the robots that can be at its start soonest.

A role with many candidates is evaluated on arrays (one robot per row): the same arithmetic
on the same floats as the loop over candidates, so both give the same choices; the distances
come from a table per mission filled by `math.hypot` (numpy's hypot differs from it in the last
bit for about one pair in 170, which would move ties), each pair computed once per process.
"""

from __future__ import annotations

import math
import random
import heapq
from bisect import bisect_left, bisect_right, insort
from itertools import accumulate
from typing import TYPE_CHECKING

from missions.model import Mission, Point, Task

from .beliefs import Beliefs
from .coalition import robot_sort_key
from .costs import FAILURE_PENALTY, execution_time
from .mission_memo import MissionMemo

if TYPE_CHECKING:
    import numpy as np

# numpy is imported where arrays are used, never at module load: an agent process of an
# ordinary team stays below both thresholds and should not pay numpy's ~10 MB per process
# (tests/test_agent_imports.py).

# A role with at least this many candidates is evaluated on arrays: below it the loop is
# cheaper than numpy's fixed cost per call (a role of 50: 57 us on arrays, 86 us in the loop,
# on a loaded machine; whole plans of 60 robots were no faster at 40).
VECTOR_MIN = 64
# ... and a weighted draw among at least this many eligible tasks (the same reasoning).
ARRAY_DRAWS_MIN = 96


class Graph:
    """The precedence among the tasks being planned (the same for every pass of a plan)."""

    def __init__(self, tasks: dict[str, Task]):
        self.pending0 = {t: sum(1 for d in task.deps if d in tasks) for t, task in tasks.items()}
        self.succ: dict[str, list[str]] = {t: [] for t in tasks}
        for t, task in tasks.items():
            for d in task.deps:
                if d in self.succ:
                    self.succ[d].append(t)
        self.roots = sorted(t for t, n in self.pending0.items() if n == 0)


def activity_order(graph: Graph, prio: dict[str, float],
                   rng: random.Random | None) -> list[str]:
    """A topological order: by latest finish (rng None), or drawn with weights favouring it."""
    if rng is None:
        return _order_by_priority(graph, prio)
    pending = dict(graph.pending0)
    succ = graph.succ
    eligible = list(graph.roots)  # kept sorted, their priorities `p` beside them
    p = [prio[t] for t in eligible]
    out = []
    while eligible:
        # rng.choices(eligible, weights), spelled out: half the time, the same draws
        if len(p) >= ARRAY_DRAWS_MIN:
            i = _draw_on_arrays(p, rng.random())
        else:
            worst = max(p)
            cum = list(accumulate([worst - x + 1.0 for x in p]))
            i = bisect_right(cum, rng.random() * (cum[-1] + 0.0), 0, len(cum) - 1)
        pick = eligible.pop(i)
        del p[i]
        out.append(pick)
        for s in succ[pick]:
            pending[s] -= 1
            if pending[s] == 0:
                j = bisect_left(eligible, s)
                eligible.insert(j, s)
                p.insert(j, prio[s])
    return out


def _draw_on_arrays(p: list[float], u: float) -> int:
    """The draw of `activity_order` over many eligible tasks, with the weights and their
    running sums on arrays: `np.cumsum` adds left to right as `accumulate` does, so the sums,
    and the task the draw lands on, are the same."""
    import numpy as np
    w = np.array(p)
    cum = np.cumsum((w.max() - w) + 1.0)
    return min(int(np.searchsorted(cum, u * (cum[-1] + 0.0), side="right")), len(p) - 1)


def _order_by_priority(graph: Graph, prio: dict[str, float]) -> list[str]:
    """The least (latest finish, id) eligible task first, from a heap."""
    pending = dict(graph.pending0)
    heap = [(prio[t], t) for t in graph.roots]
    heapq.heapify(heap)
    out = []
    while heap:
        _, pick = heapq.heappop(heap)
        out.append(pick)
        for s in graph.succ[pick]:
            pending[s] -= 1
            if pending[s] == 0:
                heapq.heappush(heap, (prio[s], s))
    return out


class _Distances:
    """Distance from a place (a robot's start pose or anchor, a task's end) to a task's start,
    per mission: rows are places (numbered as first seen), columns the mission's tasks; NaN
    until first needed. Shared by every plan of the process, as the places repeat."""

    def __init__(self, m: Mission):
        import numpy as np
        self.col = {t.id: j for j, t in enumerate(m.tasks)}
        self.starts = [m.task_start(t) for t in m.tasks]
        self.row: dict[Point, int] = {}
        self.places: list[Point] = []
        self.table = np.full((len(m.robots) + len(m.tasks) + 8, len(m.tasks)), np.nan)

    def place(self, p: Point) -> int:
        import numpy as np
        i = self.row.get(p)
        if i is None:
            i = self.row[p] = len(self.places)
            self.places.append(p)
            if i >= self.table.shape[0]:  # a place neither a pose nor a task's end: grow
                more = np.full((self.table.shape[0], self.table.shape[1]), np.nan)
                self.table = np.vstack([self.table, more])
        return i

    def column(self, task: str, rows: np.ndarray) -> np.ndarray:
        """Distances from the places `rows` to `task`'s start (filled where missing)."""
        import numpy as np
        j = self.col[task]
        got = self.table[rows, j]
        missing = np.flatnonzero(np.isnan(got))
        if len(missing):
            sx, sy = self.starts[j]
            hypot, places = math.hypot, self.places
            for k in missing.tolist():
                px, py = places[rows[k]]
                got[k] = self.table[rows[k], j] = hypot(px - sx, py - sy)
        return got


_distances = MissionMemo(dict)


def _distances_of(m: Mission) -> _Distances:
    memo = _distances.of(m)
    if "d" not in memo:
        memo["d"] = _Distances(m)
    return memo["d"]


class PlanTable:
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
        self._arrays = _Arrays(self, robots, by_caps) if not self.zero and any(
            len(able) >= VECTOR_MIN for able in by_caps.values()) else None

    def duration(self, tid: str, speed: float) -> float:
        got = self._durations.get((tid, speed))
        if got is None:
            got = self._durations[(tid, speed)] = execution_time(self.m, self.tasks[tid], speed)
        return got


class _Arrays:
    """The plan table's robots as array rows (for roles with many candidates): speed, rank in
    robot order, the candidates of each capability set as row numbers."""

    def __init__(self, table: PlanTable, robots: tuple[str, ...],
                 by_caps: dict[tuple[str, ...], tuple[str, ...]]):
        import numpy as np
        self.robots = robots
        self.index = {r: i for i, r in enumerate(robots)}
        self.speed = np.array([table.speed[r] for r in robots])
        ranked = sorted(robots, key=robot_sort_key)
        self.order = np.empty(len(robots), dtype=np.int64)
        self.order[[self.index[r] for r in ranked]] = np.arange(len(robots))
        self.rows = {able: np.array([self.index[r] for r in able], dtype=np.int64)
                     for able in by_caps.values()}
        self.dist = _distances_of(table.m)


class _State:
    """Where each robot is free and when during one pass, as dicts (the loop) and, when the
    table has arrays, as arrays too (`place`: row of its place in the distance table)."""

    def __init__(self, table: PlanTable, base: dict):
        self.free_at = {r: s.free_at for r, s in base.items()}
        self.pos = {r: s.pos for r, s in base.items()}
        arr = table._arrays
        if arr is not None:
            import numpy as np
            self.free_arr = np.array([self.free_at[r] for r in arr.robots])
            self.place = np.array([arr.dist.place(self.pos[r]) for r in arr.robots],
                                  dtype=np.int64)

    def move(self, table: PlanTable, members: tuple[str, ...], end: float, end_pos: Point) -> None:
        for r in members:
            self.free_at[r] = end
            self.pos[r] = end_pos
        arr = table._arrays
        if arr is not None:  # (one item at a time: cheaper than numpy's fancy indexing)
            place = arr.dist.place(end_pos)
            for r in members:
                i = arr.index[r]
                self.free_arr[i] = end
                self.place[i] = place


def list_schedule(table: PlanTable, order: list[str], base: dict,
                  fixed_end: dict[str, float], t0: float) -> dict[str, tuple]:
    """Serial list schedule in `order`: task -> (start, finish, members). `base`: robot -> its
    slot (`free_at`, `pos`) when the plan begins."""
    state = _State(table, base)
    finish: dict[str, float] = {}
    planned: dict[str, tuple] = {}
    tasks = table.tasks
    for tid in order:
        task = tasks[tid]
        es = t0 if task.window is None else max(t0, task.window[0])
        for d in task.deps:
            es = max(es, finish.get(d, fixed_end.get(d, t0)))
        chosen = choose_members(table, tid, state)
        if chosen is None:
            continue
        start = max([es] + [a for _, a in chosen])
        members = tuple(r for r, _ in chosen)
        speed = min(table.type_speed[r] for r in members)
        end = start + table.duration(tid, speed)
        finish[tid] = end
        planned[tid] = (start, end, members)
        state.move(table, members, end, table.end[tid])
    return planned


def choose_members(table: PlanTable, tid: str,
                   state: _State) -> list[tuple[str, float]] | None:
    """Per role (scarcest first), the robots that can be at the task's start soonest (ties:
    robot order)."""
    used: set[str] = set()
    chosen: list[tuple[str, float]] = []
    for count, able in table.roles[tid]:
        if len(able) >= VECTOR_MIN and table._arrays is not None:
            got = _role_on_arrays(table, tid, count, able, used, state)
        else:
            got = _role_in_loop(table, tid, count, able, used, state)
        if got is None:
            return None
        for r, arrive in got:
            used.add(r)
            chosen.append((r, arrive))
    return chosen


def _role_in_loop(table: PlanTable, tid: str, count: int, able: tuple[str, ...],
                  used: set[str], state: _State) -> list[tuple[str, float]] | None:
    sx, sy = table.start[tid]
    penalized = table.penalized[tid]
    speed, key = table.speed, table.key
    free_at, pos = state.free_at, state.pos
    hypot = math.hypot
    cands = []
    for r in able:
        if r in used:
            continue
        if table.zero:
            arrive = free_at[r] + 0.0
        else:
            px, py = pos[r]
            arrive = free_at[r] + hypot(px - sx, py - sy) / speed[r]
        # A robot that failed this task comes after every other, but when it is the only one
        # left it is planned for its real arrival, not FAILURE_PENALTY later (the team waited
        # that long for it before).
        rank = arrive + FAILURE_PENALTY if r in penalized else arrive
        cands.append((rank, key[r], arrive, r))
    if len(cands) < count:
        return None
    # most roles want one robot: the least candidate, without sorting them all
    return [(r, arrive) for _, _, arrive, r in
            ([min(cands)] if count == 1 else sorted(cands)[:count])]


def _role_on_arrays(table: PlanTable, tid: str, count: int, able: tuple[str, ...],
                    used: set[str], state: _State) -> list[tuple[str, float]] | None:
    """`_role_in_loop` on arrays: the same sums of the same floats, the same order (rank,
    then robot order, which is unique per robot)."""
    import numpy as np
    arr = table._arrays
    rows = arr.rows[able]
    if used:
        rows = rows[~np.isin(rows, [arr.index[r] for r in used])]
    if len(rows) < count:
        return None
    dist = arr.dist.column(tid, state.place[rows])
    arrive = state.free_arr[rows] + dist / arr.speed[rows]
    rank = arrive
    penalized = table.penalized[tid]
    if penalized:
        hit = np.isin(rows, [arr.index[r] for r in penalized if r in arr.index])
        rank = np.where(hit, arrive + FAILURE_PENALTY, arrive)
    if count == 1:
        low = np.flatnonzero(rank == rank.min())
        picks = [low[np.argmin(arr.order[rows[low]])]] if len(low) > 1 else [low[0]]
    else:
        picks = np.lexsort((arr.order[rows], rank))[:count].tolist()
    return [(arr.robots[rows[k]], float(arrive[k])) for k in picks]

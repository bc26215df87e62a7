"""Task classification for one robot (DPTSS §IV-A definitions), kept incrementally.

- suitable:     the robot has the capabilities of at least one of the task's roles;
- executable:   the robots alive can fill every role (a robot fills one role);
- in execution: a coalition owns the task or an auction for it is open;
- achieved:     the world reported it achieved;
- closed:       an optional task that can no longer happen (missions.optional): ineligible;
- eligible:     suitable, executable, neither in execution nor achieved;
- active:       eligible and every predecessor achieved;  inactive: eligible, waiting on one.

Only tasks touched by a change are reclassified: an achievement dirties the task and its
successors, an auction or coalition change dirties its task, a death or birth dirties all.
"""

from __future__ import annotations

from collections.abc import Iterable

from missions.model import Mission, Task

from .beliefs import Beliefs
from .mission_memo import MissionMemo

CLASSES = ("ineligible", "achieved", "in_execution", "active", "inactive")


def role_slots(task: Task) -> list[int]:
    """Role index per slot: a task with roles [2 pushers, 1 camera] has slots [0, 0, 1]."""
    return [i for i, r in enumerate(task.roles) for _ in range(r.count)]


def can_fill(mission: Mission, task: Task, robots: list[str]) -> bool:
    """True when `robots` can fill every role of `task`, one role per robot.

    Robots of one type are interchangeable, so this is a flow from roles (their counts) to robot
    types (how many of them are in `robots`): counted directly when no type can fill two roles,
    else a max-flow on that small graph.
    """
    if sum(r.count for r in task.roles) > len(robots):
        return False
    return can_fill_types(mission, task, type_counts(mission, robots))


def type_counts(mission: Mission, robots: Iterable[str]) -> dict[str, int]:
    """How many of `robots` there are of each robot type."""
    per_type: dict[str, int] = {}
    for r in robots:
        t = mission.robot_by_id[r].type
        per_type[t] = per_type.get(t, 0) + 1
    return per_type


def staffable_tasks(mission: Mission, beliefs: Beliefs, classifier: "Classifier") -> list[str]:
    """Tasks open to the free robots right now: not achieved, not in execution, predecessors
    achieved, executable, and the robots not busy could fill every role. The same for every
    robot's choice, so a strategy computes it once per selection."""
    busy = beliefs.busy_robots()
    free = type_counts(mission, (r for r in beliefs.alive if r not in busy))
    return [t for t, s in beliefs.tasks.items() if not s.achieved and t not in beliefs.closed
            and not beliefs.in_execution(t)
            and beliefs.deps_done(s.task) and classifier.executable(t)
            and can_fill_types(mission, s.task, free)]


def can_fill_types(mission: Mission, task: Task, per_type: dict[str, int]) -> bool:
    """`can_fill` for a team given as robots per type."""
    need = sum(r.count for r in task.roles)
    if need > sum(per_type.values()):
        return False
    fits = {t: [i for i, role in enumerate(task.roles) if mission.robot_types[t].has_all(role.caps)]
            for t in per_type}
    if all(len(f) <= 1 for f in fits.values()):
        have = [0] * len(task.roles)
        for t, f in fits.items():
            if f:
                have[f[0]] += per_type[t]
        return all(h >= role.count for h, role in zip(have, task.roles))
    import networkx as nx  # (only here: each robot process would pay its import otherwise)

    g = nx.DiGraph()
    for i, role in enumerate(task.roles):
        g.add_edge("src", ("role", i), capacity=role.count)
    for t, f in fits.items():
        for i in f:
            g.add_edge(("role", i), ("type", t))
        g.add_edge(("type", t), "sink", capacity=per_type[t])
    if "sink" not in g:
        return False
    return nx.maximum_flow_value(g, "src", "sink") >= need


# Whether a team (robots per type) can fill a task's roles, shared by the cores of one process
# (`muster sim` runs a thousand robots that each ask it of every task): (task, team) -> answer.
_FILLABLE = MissionMemo()


def _fillable(mission: Mission, task: Task, per_type: dict[str, int],
              key: tuple[tuple[str, int], ...]) -> bool:
    answers = _FILLABLE.of(mission)
    got = answers.get((task.id, key))
    if got is None:
        got = answers[(task.id, key)] = can_fill_types(mission, task, per_type)
    return got


class Classifier:
    """Keeps the class of every task for robot `beliefs.me`, recomputing only what changed."""

    def __init__(self, beliefs: Beliefs):
        self.b = beliefs
        m = beliefs.mission
        my_type = m.robot_type(beliefs.me)
        self.suitable = {t.id for t in m.tasks if any(my_type.has_all(r.caps) for r in t.roles)}
        self.successors: dict[str, list[str]] = {t.id: [] for t in m.tasks}
        for t in m.tasks:
            for d in t.deps:
                self.successors[d].append(t.id)
        self.cls: dict[str, str] = {}
        self._executable: dict[str, bool] = {}
        self._alive_seen = -1  # beliefs.alive_version the executability was computed for
        self._alive_types: dict[str, int] = {}
        self._alive_key: tuple[tuple[str, int], ...] = ()
        self._dirty: set[str] = set(beliefs.tasks)
        self._critical_key: tuple | None = None
        self.version = 0  # bumped whenever some task changes class
        self._critical: list[tuple[str, float]] = []
        self._plan_tasks_key: tuple | None = None
        self._plan_tasks: list[str] = []

    def touch(self, task_id: str) -> None:
        self._dirty.add(task_id)

    def touch_achieved(self, task_id: str) -> None:
        self._dirty.add(task_id)
        self._dirty.update(self.successors[task_id])

    def refresh(self) -> dict[str, str]:
        self._follow_alive()
        for tid in self._dirty:
            c = self._classify(tid)
            if self.cls.get(tid) != c:
                self.cls[tid] = c
                self.version += 1
        self._dirty.clear()
        return self.cls

    def _follow_alive(self) -> None:
        """A robot born or lost changes what the team can fill: every task is reclassified."""
        if self.b.alive_version != self._alive_seen:
            self._alive_seen = self.b.alive_version
            self._alive_types = type_counts(self.b.mission, self.b.alive)
            self._alive_key = tuple(sorted(self._alive_types.items()))
            self._executable.clear()
            self._dirty.update(self.b.tasks)

    def executable(self, task_id: str) -> bool:
        self._follow_alive()
        if task_id not in self._executable:
            task = self.b.tasks[task_id].task
            self._executable[task_id] = _fillable(self.b.mission, task, self._alive_types,
                                                  self._alive_key)
        return self._executable[task_id]

    def _classify(self, tid: str) -> str:
        b = self.b
        ts = b.tasks[tid]
        if ts.achieved:
            return "achieved"
        if tid in b.closed and ts.started_at < 0 and not b.in_execution(tid):
            return "ineligible"
        if tid not in self.suitable or not self.executable(tid):
            return "ineligible"
        if b.in_execution(tid):
            return "in_execution"
        return "active" if b.deps_done(ts.task) else "inactive"

    def of(self, cls: str) -> list[str]:
        return [t for t, c in self.refresh().items() if c == cls]

    def eligible(self) -> list[str]:
        return [t for t, c in self.refresh().items() if c in ("active", "inactive")]

    def eligible_for_plan(self) -> list[str]:
        """Fleet-wide (not only this robot's) tasks a look-ahead schedules: not achieved, not
        started (per the world), executable, and not waiting on a task that can never run."""
        self.refresh()
        b = self.b
        # It reads only the tasks' achievements and starts, the closed tasks and the robots
        # alive (executability): every look-ahead asks, but these change far less often.
        key = (b.facts_version, b.alive_version, len(b.alive), len(b.closed))
        if key != self._plan_tasks_key:
            self._plan_tasks, self._plan_tasks_key = self._eligible_for_plan(), key
        return list(self._plan_tasks)

    def _eligible_for_plan(self) -> list[str]:
        b = self.b
        owned = {t for t, s in b.tasks.items() if s.started_at >= 0}
        out: list[str] = []
        ok: dict[str, bool] = {}

        def runnable(tid: str) -> bool:
            if tid not in ok:
                ts = b.tasks[tid]
                ok[tid] = ts.achieved or tid in owned or (
                    tid not in b.closed and self.executable(tid) and all(runnable(d) for d in ts.task.deps))
            return ok[tid]

        for tid, ts in b.tasks.items():
            if not ts.achieved and tid not in owned and runnable(tid):
                out.append(tid)
        return out


def critical_list(beliefs: Beliefs, classifier: Classifier) -> list[tuple[str, float]]:
    """Eligible tasks with P(t) = required / suitable robots alive > 0.5, highest P first.

    For a task with several roles P is taken over its tightest role. Cached per belief version.
    """
    classifier.refresh()
    key = (classifier.version, beliefs.alive_version)
    if classifier._critical_key == key:
        return classifier._critical
    eligible = classifier.eligible()
    out: list[tuple[str, float]] = []
    for tid in eligible:
        task = beliefs.tasks[tid].task
        p = 0.0
        for role in task.roles:
            n = beliefs.capable_alive(role.caps)
            p = max(p, role.count / n if n else float("inf"))
        if p > 0.5:
            out.append((tid, p))
    out.sort(key=lambda x: (-x[1], x[0]))
    classifier._critical_key, classifier._critical = key, out
    return out

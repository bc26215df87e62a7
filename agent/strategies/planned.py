"""Planned: a central schedule executed by the robots as planned (issue 15).

The retirement-home paper's alternative to deciding on the spot: a constraint-programming
solver schedules every robot centrally, and the robots carry the schedule out. Here the
schedule is `muster solve`'s (its JSON: `schedule`, a list of `task`, `start`, `end`,
`robots`); every robot reads the same file (option `schedule`) and follows its own part:

- the same assignments: a task is done by exactly the robots the schedule names; the planned
  lead (the lowest id of them) calls for bids, the planned members bid, every other robot
  refuses, and the lead waits for the planned members only (`expected_bidders`), so the core's
  auction, award and join machinery forms exactly the planned coalition;
- the same order: a robot's tasks are those naming it, by planned start; it pursues the next
  one once its predecessors are achieved and every planned member has achieved its own earlier
  tasks (the coalition can be present), and meanwhile drives to where that task begins
  (`standby`), since the schedule's travel assumes a robot leaves as soon as it is free;
- execution monitoring, no re-planning: a task whose planned member is lost, or whose attempt
  failed (a member gave it up), is never taken again and nobody else takes it, so it and all
  that waits on it stay undone and the run ends not achieved; `blocked` says why.

Times are not followed: a task starts when its conditions hold, not at its planned instant, so
with durations as estimated the run reproduces the schedule's makespan (the solver rounds each
duration and drive up to 1/100 s), and with deviations it shows what a fixed plan costs.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from missions.model import Mission, Point
from missions.roles import first_role

from ..beliefs import OpenAuction
from ..classify import can_fill
from ..coalition import robot_sort_key
from ..execution import PUSH_STANDOFF
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec, Unsupported

STANDBY_CLEAR = 0.3  # m further back than a pusher's spot: waiting, it does not touch the box


@dataclass(frozen=True)
class PlannedOptions:
    """`schedule`: the `muster solve --json` file every robot follows ("" : `muster sim`,
    `muster up` and the benches solve the mission first and fill it in)."""

    schedule: str = ""


@dataclass(frozen=True)
class Plan:
    """The schedule as the robots read it: task -> its robots, robot -> its tasks in order."""

    robots: dict[str, tuple[str, ...]]
    sequence: dict[str, tuple[str, ...]]


_plans: dict[tuple[str, float, str], Plan] = {}  # (path, mtime, mission): read once per process


def load_plan(path: str, mission: Mission) -> Plan:
    """The schedule of `path` checked against `mission`; Unsupported (one line) when it is
    unreadable or does not match (unknown task or robot, a task missing, roles unfilled)."""
    p = Path(path)
    try:
        key = (str(p.resolve()), p.stat().st_mtime, mission.id)
    except OSError as exc:
        raise Unsupported(f"schedule {path}: cannot read ({exc.strerror})") from None
    if key not in _plans:
        _plans[key] = _parse(path, p, mission)
    return _plans[key]


def _parse(path: str, p: Path, mission: Mission) -> Plan:
    try:
        entries = json.loads(p.read_text(encoding="utf-8"))["schedule"]
        rows = [(str(e["task"]), float(e["start"]), tuple(str(r) for r in e["robots"]))
                for e in entries]
    except OSError as exc:
        raise Unsupported(f"schedule {path}: cannot read ({exc.strerror})") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise Unsupported(f"schedule {path}: not a muster solve JSON (schedule: {exc})") from None
    robots: dict[str, tuple[str, ...]] = {}
    for task, _, members in rows:
        if task not in mission.task_by_id:
            raise Unsupported(f"schedule {path}: task {task!r} is not in mission "
                              f"{mission.id!r}")
        for r in members:
            if r not in mission.robot_by_id:
                raise Unsupported(f"schedule {path}: task {task!r}: robot {r!r} is not in "
                                  f"mission {mission.id!r}'s fleet")
        if task in robots:
            raise Unsupported(f"schedule {path}: task {task!r} is scheduled twice")
        if not can_fill(mission, mission.task_by_id[task], list(members)):
            raise Unsupported(f"schedule {path}: task {task!r}: robots {' '.join(members)} "
                              "cannot fill its roles")
        robots[task] = members
    missing = [t.id for t in mission.tasks if t.id not in robots]
    if missing:
        raise Unsupported(f"schedule {path}: task {missing[0]!r} of mission {mission.id!r} is "
                          "not scheduled")
    order = sorted(rows, key=lambda row: (row[1], row[0]))
    sequence = {r.id: tuple(t for t, _, members in order if r.id in members)
                for r in mission.robots}
    return Plan(robots, sequence)


def blocked_why(plan: Plan, task: str, alive: set[str], gave_up: set[str] = frozenset()
                ) -> str | None:
    """Why `task` can no longer be done as `plan` says (a planned member lost, or a member gave
    it up), or None. The robots and `muster up`'s supervisor judge it alike."""
    lost = [r for r in plan.robots[task] if r not in alive]
    if lost:
        return f"planned robot {lost[0]} lost"
    if gave_up:
        return f"failed (given up by {' '.join(sorted(gave_up))})"
    return None


class Planned(Strategy):
    name = "planned"

    def __init__(self, view, options: PlannedOptions | None = None):
        super().__init__(view, options or PlannedOptions())
        if not self.options.schedule:
            raise Unsupported("needs a schedule: --strategy-opt schedule=FILE (a muster solve "
                              "--json file), or let muster sim / up / bench solve it")
        self.plan = load_plan(self.options.schedule, view.mission)
        self._standby: tuple[str, Point | None] | None = None  # (task, where to wait for it)

    # ------------------------------------------------------------------ the plan's state
    def next_task(self, robot: str) -> str | None:
        """The first task of `robot`'s part not achieved yet (None: its part is done)."""
        tasks = self.view.beliefs.tasks
        return next((t for t in self.plan.sequence[robot] if not tasks[t].achieved), None)

    def blocked(self, task: str) -> str | None:
        """Why `task` can never be done as planned (None: it still can): execution
        monitoring reports, it does not repair."""
        b = self.view.beliefs
        return blocked_why(self.plan, task, b.alive, b.tasks[task].penalized)

    def due(self, task: str) -> bool:
        """Its predecessors are achieved and every planned member is at it in its part."""
        b = self.view.beliefs
        return (not b.tasks[task].achieved and b.deps_done(b.tasks[task].task)
                and self.blocked(task) is None
                and all(self.next_task(r) == task for r in self.plan.robots[task]))

    def lead_of(self, task: str) -> str:
        return min(self.plan.robots[task], key=robot_sort_key)

    # ------------------------------------------------------------------ the interface
    def select(self, now: float) -> Selection | None:
        me = self.view.me
        task = self.next_task(me)
        if task is None or not self.due(task):
            return None
        return Selection(task, lead=self.lead_of(task) == me)

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        me = self.view.me
        if me not in self.plan.robots[auction.task] or self.next_task(me) != auction.task:
            return BidDecision(reason="committed")  # the plan gives it to others, or later
        role = first_role(self.view.mission, me, auction.roles)
        if role < 0:
            return BidDecision(reason="unsuitable")
        return BidDecision(role, 0.0)  # (only the planned members bid: any cost wins)

    def expected_bidders(self, task: str, roles: tuple, now: float) -> set[str]:
        """The planned members: nobody else will bid, so the round waits for them only."""
        alive = self.view.beliefs.alive
        return {r for r in self.plan.robots[task] if r in alive and r != self.view.me}

    def standby(self, now: float) -> Point | None:
        """Where to wait for the next task: where it begins (short of a box, not to push it
        before the coalition is there)."""
        v = self.view
        task = self.next_task(v.me)
        if task is None or v.mission.zero_travel or self.blocked(task):
            return None
        if self._standby is None or self._standby[0] != task:
            # (worked out once per task, from where the robot was: a spot recomputed as it
            # drives would wobble in the last digit and send a new goto every decision)
            self._standby = (task, self._spot(task))
        return self._standby[1]

    def _spot(self, task: str) -> Point | None:
        v = self.view
        t = v.mission.task_by_id[task]
        goal = v.mission.task_start(t)
        if t.type == "push" and t.object:
            # Behind the box, opposite where it goes (as agent.execution's approach point),
            # a little further back: the pushers wait on the right side without touching it.
            box = v.mission.box(t.object)
            end = v.mission.task_end(t)
            dx, dy = goal[0] - end[0], goal[1] - end[1]
            n = math.hypot(dx, dy) or 1.0
            off = (max(box.size) / 2 + v.mission.robot_type(v.me).radius + PUSH_STANDOFF
                   + STANDBY_CLEAR)
            goal = (goal[0] + dx / n * off, goal[1] + dy / n * off)
        x, y = v.body.pos
        if math.hypot(goal[0] - x, goal[1] - y) <= 1e-6:
            return None
        return (round(goal[0], 6), round(goal[1], 6))

    def undone(self) -> list[tuple[str, str]]:
        """The tasks of the plan that can no longer be done, each with why (for a report)."""
        return [(t, why) for t in self.plan.robots if (why := self.blocked(t))
                and not self.view.beliefs.tasks[t].achieved]


SPEC = StrategySpec(
    name="planned",
    summary="issue 15: muster solve's central schedule followed as planned (same robots, "
            "same order), monitored, never re-planned",
    make=lambda view, options: Planned(view, options),
    options=PlannedOptions)

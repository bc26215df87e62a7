"""Greedy baseline: the nearest free task, first come first served.

No look-ahead, no critical list: a free robot opens an auction for the active task it can reach
soonest; a free robot bids for any auction it can serve. The protocol's conflict rules are the
only coordination.
"""

from __future__ import annotations

from missions.roles import first_role

from ..beliefs import OpenAuction
from ..classify import staffable_tasks
from ..coalition import robot_sort_key
from ..costs import FAILURE_PENALTY, reach_time
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec


class Greedy(Strategy):
    name = "greedy"

    def select(self, now: float) -> Selection | None:
        v = self.view
        staffable = self._staffable()
        tid = self._choice(v.me, v.body.pos, now, staffable)
        if tid is None:
            return None
        # Consistent tie-breaking: of the free robots whose own greedy choice is this task, the
        # lowest id leads its auction; the others wait for its call instead of flooding the team.
        busy = v.beliefs.busy_robots()
        same = [r for r in v.beliefs.alive if r not in busy and r != v.me
                and self._choice(r, v.beliefs.peers[r].pos, now, staffable) == tid]
        task = v.beliefs.tasks[tid].task
        mine = (self._reach(v.me, v.body.pos, task, now), robot_sort_key(v.me))
        return Selection(tid, lead=all(
            mine < (self._reach(r, v.beliefs.peers[r].pos, task, now), robot_sort_key(r))
            for r in same))

    def _reach(self, robot: str, pos, task, now: float) -> float:
        return round(self._cost(robot, pos, task, now), 9)

    def _cost(self, robot: str, pos, task, now: float) -> float:
        """Its reach time, plus the failure penalty for a task it failed: the others first,
        and still it when nobody else can do the task."""
        rt = self.view.mission.robot_type(robot)
        late = FAILURE_PENALTY if robot in self.view.beliefs.tasks[task.id].penalized else 0.0
        return reach_time(self.view.mission, rt, pos, now, now, task) + late

    def _choice(self, robot: str, pos, now: float, staffable: list[str]) -> str | None:
        """The task of `staffable` that `robot` can reach soonest (ties: lower task id)."""
        v = self.view
        rt = v.mission.robot_type(robot)
        best: tuple[float, str] | None = None
        for tid in staffable:
            task = v.beliefs.tasks[tid].task
            if not any(rt.has_all(r.caps) for r in task.roles):
                continue
            c = self._cost(robot, pos, task, now)
            if best is None or (c, tid) < best:
                best = (c, tid)
        return best[1] if best else None

    def _staffable(self) -> list[str]:
        v = self.view
        return staffable_tasks(v.mission, v.beliefs, v.classifier)

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v = self.view
        task = v.beliefs.tasks[auction.task].task
        if auction.task not in v.classifier.suitable:
            return BidDecision(reason="unsuitable")
        if v.me in v.beliefs.busy_robots():
            return BidDecision(reason="busy")
        role = first_role(v.mission, v.me, auction.roles)
        if role < 0:
            return BidDecision(reason="unsuitable")
        return BidDecision(role, self._cost(v.me, v.body.pos, task, now))


SPEC = StrategySpec(
    name="greedy",
    summary="baseline: the nearest task a robot can do, first come first served",
    make=lambda view, options: Greedy(view, options))

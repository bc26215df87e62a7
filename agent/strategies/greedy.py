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
from ..costs import reach_time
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
        rt = self.view.mission.robot_type(robot)
        return round(reach_time(self.view.mission, rt, pos, now, now, task), 9)

    def _choice(self, robot: str, pos, now: float, staffable: list[str]) -> str | None:
        """The task of `staffable` that `robot` can reach soonest (ties: lower task id)."""
        v = self.view
        rt = v.mission.robot_type(robot)
        best: tuple[float, str] | None = None
        for tid in staffable:
            task = v.beliefs.tasks[tid].task
            if robot in v.beliefs.tasks[tid].penalized or \
                    not any(rt.has_all(r.caps) for r in task.roles):
                continue
            c = reach_time(v.mission, rt, pos, now, now, task)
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
        rt = v.mission.robot_type(v.me)
        return BidDecision(role, reach_time(v.mission, rt, v.body.pos, now, now, task))


SPEC = StrategySpec(
    name="greedy",
    summary="baseline: the nearest task a robot can do, first come first served",
    make=lambda view, options: Greedy(view, options))

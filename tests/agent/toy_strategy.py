"""The worked example of docs/core.md, kept as a test fixture: a strategy is one module and
one registration. A free robot takes the first open task it can fill (or, with the option
pick=random, one drawn from its seeded random source), always leads that task's auction, and
bids its distance to the task's start."""

from __future__ import annotations

from dataclasses import dataclass

from agent.beliefs import OpenAuction
from agent.strategies import StrategySpec, register
from agent.strategy import BidDecision, Selection, Strategy
from missions.model import distance
from missions.roles import first_role


@dataclass(frozen=True)
class FirstOptions:
    pick: str = "first"  # "first" (by task id) or "random"


class First(Strategy):
    name = "first"

    def select(self, now: float) -> Selection | None:
        v, b = self.view, self.view.beliefs
        open_tasks = sorted(t for t, s in b.tasks.items()
                            if not s.achieved and b.deps_done(s.task) and not b.in_execution(t)
                            and v.classifier.executable(t)
                            and first_role(v.mission, v.me, s.task.roles) >= 0)
        if not open_tasks:
            return None
        task = v.rng.choice(open_tasks) if self.options.pick == "random" else open_tasks[0]
        return Selection(task, lead=True)

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v = self.view
        role = first_role(v.mission, v.me, auction.roles)
        if role < 0:
            return BidDecision(reason="unsuitable")
        if v.me in v.beliefs.busy_robots():
            return BidDecision(reason="busy")
        start = v.mission.task_start(v.beliefs.tasks[auction.task].task)
        return BidDecision(role, distance(v.body.pos, start))


SPEC = register(StrategySpec(name="first", summary="toy: the first open task it can do",
                             make=First, options=FirstOptions))

"""The auctioneer's side of the contract net (DPTSS §IV-C, Algorithm 3): opening a call for
bids for the task the strategy selected (or beginning at once when one robot suffices),
closing it at its deadline or once every suitable robot answered, awarding the cheapest set of
robots that fills every role, and recruiting for a coalition short of members. A round that
could not fill its roles is retried after a backoff. Part of the decision core (agent.core).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from protocol.messages import Auction, Award, Intent, Member

from .auction import Round, missing_roles
from .coalition import Coalition, robot_sort_key
from .costs import task_cost

if TYPE_CHECKING:
    from .core import DecisionCore


class Auctioneer:
    def __init__(self, core: "DecisionCore") -> None:
        self.core = core
        self.round: Round | None = None
        self._seq = 0
        # task -> (not before, belief version then): a failed round is retried once something
        # changed (and the short backoff passed), or after the long retry period regardless.
        self.backoff: dict[str, tuple[float, int]] = {}

    def open(self, task_id: str, recruit_for: Coalition | None = None) -> None:
        k = self.core
        k.waiting = None  # (a wait left from before would make us take the lead at once)
        task = k.b.tasks[task_id].task
        rt = k.mission.robot_type(k.me)
        free_at, pos = k.view.my_free_at(k.now)
        cost = min(task_cost(k.mission, rt, pos, free_at, k.now, task), 1e8)
        self._seq += 1
        aid = f"{task_id}.{k.me}.{self._seq}"
        if recruit_for is not None:
            roles, role_map = missing_roles(task, recruit_for.missing(k.required(task_id)))
        else:
            roles, role_map = k.roles(task_id), tuple(range(len(task.roles)))
        can_fill = any(rt.has_all(r.caps) for r in roles)
        if recruit_for is None and task.reqno == 1 and can_fill and k.reqno(task_id) == 1:
            # Algorithm 3: "directly begin execution" when one robot suffices.
            k.emit(Intent(task=task_id, cost=cost))
            award = Award(task=task_id, auction_id=aid,
                          members=(Member(robot=k.me, role=0, cost=cost),))
            k.emit(award)
            k.keeper.apply_award(k.me, award)
            return
        deadline = k.now + k.config.auction_timeout
        a = Auction(task=task_id, auction_id=aid, roles=roles, deadline=deadline, cost=cost,
                    basis=k.b.world_time)
        k.listen("bid", task_id, True)
        k.listen("join", task_id, True)
        k.emit(a)
        k.b.add_auction(a, k.me, k.now)
        k.cls.touch(task_id)
        members = set(recruit_for.members) if recruit_for else set()
        expected = k.strategy.expected_bidders(task_id, roles, k.now) - members
        self.round = Round(task_id, aid, roles, role_map, deadline, expected,
                           recruit=recruit_for is not None, members=frozenset(members))
        if can_fill and recruit_for is None:
            self.round.record_bid(k.me, cost)
        k.waiting = None
        if self.round.complete(k.b.alive):
            self.close_round()

    def record(self, sender: str, auction_id: str, cost: float | None) -> None:
        """A bid (`cost`) or a no-bid (None) for our round."""
        r = self.round
        if r is None or r.auction_id != auction_id:
            return
        if cost is None:
            r.record_no_bid(sender)
        else:
            r.record_bid(sender, cost)
        self.core.touch()

    def cancel_round(self) -> None:
        k = self.core
        r = self.round
        if r is None:
            return
        self.round = None
        k.listen("bid", r.task, False)
        k.emit(Auction(task=r.task, auction_id=r.auction_id, roles=r.roles,
                       deadline=r.deadline, cost=0.0, cancel=True))
        k.b.drop_auction(r.task, r.auction_id)
        k.cls.touch(r.task)

    def close_due(self) -> None:
        """Close our round at its deadline, or once every suitable robot answered."""
        k = self.core
        if self.round is not None and (k.now >= self.round.deadline
                                       or self.round.complete(k.b.alive)):
            self.close_round()

    def close_round(self) -> None:
        k = self.core
        r = self.round
        assert r is not None
        chosen = r.award(k.mission, k.b.alive)
        if chosen is None or k.b.achieved(r.task):
            self.cancel_round()
            self.back_off(r.task)
            return
        self.round = None
        k.listen("bid", r.task, False)
        if r.recruit:
            c = k.b.live_coalition(r.task)
            if c is None:
                self.cancel_round()
                return
            old = [Member(robot=rb, role=role, cost=c.costs.get(rb, 0.0))
                   for rb, role in c.members.items()]
            chosen = sorted(old + chosen, key=lambda mb: robot_sort_key(mb.robot))
            award = Award(task=r.task, auction_id=r.auction_id, members=tuple(chosen),
                          coalition=c.auction_id)
        else:
            award = Award(task=r.task, auction_id=r.auction_id, members=tuple(chosen))
        k.emit(award)
        k.keeper.apply_award(k.me, award)

    def back_off(self, task: str) -> None:
        k = self.core
        self.backoff[task] = (k.now + k.config.retry_backoff, k.b.version)

    def may_retry(self, task: str) -> bool:
        k = self.core
        entry = self.backoff.get(task)
        if entry is None:
            return True
        until, version = entry
        if k.now >= until + k.config.retry_period or \
                (k.now >= until and k.b.version != version):
            del self.backoff[task]
            return True
        return False

    def wake_times(self) -> list[float]:
        times = [self.round.deadline] if self.round is not None else []
        for t, _ in self.backoff.values():
            times += [t, t + self.core.config.retry_period]
        return times

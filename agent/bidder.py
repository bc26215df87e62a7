"""The bidder's side of the contract net (DPTSS §IV-C): answering other robots' calls for bids.

It answers each call with a bid (a role and a cost, from the strategy) or an explicit no-bid,
holds at most one bid open at a time (`pending`), and defers a call made from a newer view of
the world than its own until that view reaches it. Part of the decision core (agent.core),
whose shared state (beliefs, body, config, the time) it reads through `core`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from protocol.messages import Auction, Bid, NoBid

from .auction import Round
from .beliefs import OpenAuction

if TYPE_CHECKING:
    from .core import DecisionCore


class Bidder:
    def __init__(self, core: "DecisionCore") -> None:
        self.core = core
        self.pending: tuple[str, str, float] | None = None  # (task, auction id, forget at)
        self.deferred: dict[str, OpenAuction] = {}  # calls for bids newer than our world view

    def on_auction(self, sender: str, a: Auction) -> None:
        k = self.core
        b = k.b
        if a.task not in b.tasks:
            return
        if a.cancel:
            b.drop_auction(a.task, a.auction_id)
            k.cls.touch(a.task)
            if self.pending and self.pending[1] == a.auction_id:
                self.pending = None
                if b.winning_auction(a.task) is None:  # it failed: do not retry at once
                    k.auctioneer.back_off(a.task)
            return
        if b.achieved(a.task) or sender not in b.alive:
            return  # (a dead auctioneer's last call, delivered late: nobody will award it)
        oa = b.add_auction(a, sender, k.now)
        k.cls.touch(a.task)
        if k.waiting and k.waiting[0] == a.task:
            k.waiting = None
        r = k.auctioneer.round
        if r is not None and r.task == a.task and not r.recruit:
            my = b.auctions.get(a.task, {}).get(r.auction_id)
            if my is not None and my.order <= oa.order:
                return  # ours wins (lower cost, then lower id): theirs will be withdrawn
            k.auctioneer.cancel_round()
        if a.basis > b.world_time + 1e-9:
            self.deferred[a.auction_id] = oa  # answer once we know what the auctioneer knew
            return
        self.respond(oa)

    def answer_deferred(self, force: bool = False) -> None:
        k = self.core
        for aid, oa in list(self.deferred.items()):
            live = k.b.auctions.get(oa.task, {}).get(aid) is oa
            if not live:
                del self.deferred[aid]
            elif force or k.now >= oa.deadline or oa.basis <= k.b.world_time + 1e-9:
                del self.deferred[aid]
                self.respond(oa)

    def respond(self, oa: OpenAuction) -> None:
        k = self.core
        win = k.b.winning_auction(oa.task)
        quiet = self.settled_in_coalition()
        if k.empty():
            k.emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason="battery"))
            return
        if win is not None and win.auction_id != oa.auction_id:
            if not quiet:
                k.emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason="withdrawn"))
            return
        dec = k.strategy.bid(oa, k.now)
        if not dec.bids and (quiet or dec.reason == "unsuitable"):
            return  # the auctioneer does not wait for us: it knows we are committed, or unfit
        round_ = k.auctioneer.round
        if dec.bids and round_ is not None and round_.task != oa.task:
            if not self.grr_prefers(oa, round_):
                dec = replace(dec, role=-1, reason="busy")
            else:
                k.auctioneer.cancel_round()
        if dec.bids and self.pending is not None and self.pending[1] != oa.auction_id:
            dec = replace(dec, role=-1, reason="busy")
        if dec.bids:
            k.listen("join", oa.task, True)  # a possible member: hear the others join
            k.emit(Bid(task=oa.task, auction_id=oa.auction_id, role=dec.role,
                       cost=min(dec.cost, 1e8)))
            self.pending = (oa.task, oa.auction_id,
                            max(oa.deadline, k.now) + k.config.award_timeout)
        else:
            k.emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason=dec.reason or "other"))

    def settled_in_coalition(self) -> bool:
        """In a coalition formed long enough ago that every auctioneer knows it (so none
        waits for our answer): refusals can stay unsaid."""
        k = self.core
        mine = k.my_coalitions()
        return bool(mine) and all(k.now - c.formed_at >= k.config.quiet_after for c in mine)

    def grr_prefers(self, other: OpenAuction, mine: Round) -> bool:
        """Greatest Resource Requirement first between auctions for different tasks; between
        equal requirements the auction order (cost, then auctioneer id) decides, so that two
        auctioneers who each need the other never both hold out."""
        k = self.core
        a, b = k.reqno(other.task), k.reqno(mine.task)
        if a != b:
            return a > b
        own = k.b.auctions.get(mine.task, {}).get(mine.auction_id)
        return own is not None and other.order < own.order

    def expire_auctions(self) -> None:
        """Forget other robots' calls for bids that ended without an award we saw (their
        auctioneer died, or the award was lost): they must not block the task for ever."""
        k = self.core
        limit = k.config.award_timeout
        for task in list(k.b.auctions):
            for aid, oa in list(k.b.auctions[task].items()):
                if oa.auctioneer != k.me and k.now > oa.deadline + limit:
                    k.b.drop_auction(task, aid)
                    k.cls.touch(task)

    def forget_auctioneer(self, node: str) -> None:
        """A peer is gone: its open calls for bids go (our bid for one of them with it)."""
        k = self.core
        for task in list(k.b.auctions):
            for aid, oa in list(k.b.auctions[task].items()):
                if oa.auctioneer == node:
                    k.b.drop_auction(task, aid)
                    k.cls.touch(task)
                    if self.pending and self.pending[1] == aid:
                        self.pending = None

    def wake_times(self) -> list[float]:
        k = self.core
        times = [self.pending[2]] if self.pending is not None else []
        times += [oa.deadline for oa in self.deferred.values()]
        times += [oa.deadline + k.config.award_timeout + 1e-6
                  for per in k.b.auctions.values() for oa in per.values()
                  if oa.auctioneer != k.me]
        return times

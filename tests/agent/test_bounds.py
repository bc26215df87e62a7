"""What the core keeps about others' rounds does not grow for ever."""

from __future__ import annotations

from agent.keeper import EARLY_KEEP
from agent.events import PeerMessage, Tick
from protocol.messages import Auction, Join, Role

from agent_kit import dwell_mission, started_core, task


def test_a_join_whose_award_never_comes_is_forgotten():
    m = dwell_mission(task("t1", "x", 2, 5) + task("t2", "x", 2, 5), fleet="a = 3")
    core, _ = started_core(m, "r1")
    core.handle(PeerMessage(1.0, "r2", Join(task="t2", auction_id="t2.r2.9", role=0)))
    assert "t2.r2.9" in core.keeper.early
    core.handle(Tick(1.0 + EARLY_KEEP / 2))
    assert "t2.r2.9" in core.keeper.early
    core.handle(Tick(2.0 + EARLY_KEEP))
    assert core.keeper.early == {}


def test_an_auction_keeps_its_basis_on_itself_and_goes_with_it():
    m = dwell_mission(task("t1", "x", 2, 5), fleet="a = 3")
    core, _ = started_core(m, "r1")
    a = Auction(task="t1", auction_id="t1.r2.1", roles=(Role(caps=("x",), count=2),),
                deadline=2.0, cost=5.0, basis=0.5)
    core.handle(PeerMessage(0.1, "r2", a))
    oa = core.b.auctions.get("t1", {}).get("t1.r2.1")
    assert oa is not None and oa.basis == 0.5
    assert not hasattr(core, "_bases")

"""The link-cut loss holding both sides share (protocol.linkcut), at each side's setting: the
agent's (no grace: it takes a loss outside a cut at once and gives back those of the world's
loop turn; a robot that answered a snapshot read gets longer) and the monitor's (a grace
before a loss counts, deaths it knows of never held)."""

from __future__ import annotations

import pytest

from agent.runtime import RuntimeConfig
from monitor.state import LOSS_GRACE, REJOIN_SETTLE
from protocol.linkcut import LinkCutHolder

CFG = RuntimeConfig()


def agent() -> LinkCutHolder:
    return LinkCutHolder(rejoin_settle=CFG.rejoin_settle, answered_settle=CFG.answered_settle)


def monitor(killed: frozenset[str] = frozenset()) -> LinkCutHolder:
    return LinkCutHolder(rejoin_settle=REJOIN_SETTLE, grace=LOSS_GRACE,
                         certain=lambda node: node in killed)


def nodes(due) -> list[str]:
    return [node for node, _ in due]


def test_the_settings() -> None:
    assert (CFG.rejoin_settle, CFG.answered_settle) == (5.0, 10.0)
    assert (REJOIN_SETTLE, LOSS_GRACE) == (5.0, 0.3)


@pytest.mark.parametrize("make", [agent, monitor])
def test_losses_during_a_cut_wait_for_the_world_however_long_then_the_settle(make) -> None:
    h = make()
    h.world_lost(10.0)
    assert h.cut and h.lost("r2", 10.0) and h.lost("r1", 10.1)
    assert h.settle(10.0 + 600.0, linked=True) == [] and h.holding == ("r1", "r2")
    assert not h.settling
    assert h.world_back(611.0) and not h.world_back(611.5) and h.settling
    assert h.returned("r1")  # back with the world: it never died
    assert h.settle(611.0 + REJOIN_SETTLE - 0.1) == []
    assert nodes(h.settle(611.0 + REJOIN_SETTLE)) == ["r2"] and h.holding == ()


@pytest.mark.parametrize("make", [agent, monitor])
def test_held_losses_count_in_id_order_after_the_pending_ones(make) -> None:
    h = make()
    h.world_lost(1.0)
    for node in ("r3", "r1", "r2"):
        h.lost(node, 1.0)
    h.world_back(2.0)
    assert nodes(h.settle(2.0 + REJOIN_SETTLE)) == ["r1", "r2", "r3"]


def test_the_agent_takes_a_loss_outside_a_cut_at_once() -> None:
    h = agent()
    assert h.lost("r2", 1.0) is False  # its to count: nothing kept
    assert h.settle(100.0, linked=False) == [] and not h.returned("r2")


def test_the_agent_gives_back_the_losses_of_the_worlds_turn() -> None:
    h = agent()
    assert not h.lost("r2", 1.0)  # counted at once ...
    h.world_lost(1.0)  # ... but the world's token vanished in the same loop turn
    h.hold("r2")
    assert h.holding == ("r2",)
    h.world_back(3.0)
    assert h.returned("r2") and h.settle(3.0 + CFG.answered_settle) == []


def test_the_agent_gives_a_robot_that_answered_longer_for_its_token() -> None:
    h = agent()
    h.world_lost(1.0)
    h.lost("r2", 1.0)
    h.lost("r3", 1.0)
    h.world_back(2.0)
    h.answered(["r2", "world"])
    assert nodes(h.settle(2.0 + CFG.rejoin_settle)) == ["r3"]
    assert h.settle(2.0 + CFG.answered_settle - 0.1) == []
    assert nodes(h.settle(2.0 + CFG.answered_settle)) == ["r2"]


def test_the_monitor_waits_a_grace_or_the_next_message_before_a_loss_counts() -> None:
    h = monitor()
    assert h.lost("r2", 1.0, {"recovered": True}) is False
    h.lost("r1", 1.1)
    assert h.settle(1.0 + LOSS_GRACE / 2) == []
    assert h.settle(1.0 + LOSS_GRACE) == [("r2", {"recovered": True}), ("r1", {})]
    h.lost("r3", 5.0)
    assert nodes(h.settle(5.01, linked=True)) == ["r3"]  # traffic: the link works


def test_the_monitor_holds_pending_losses_when_the_worlds_follows_in_their_grace() -> None:
    h = monitor()
    h.lost("r1", 1.0)
    h.world_lost(1.1)
    assert h.settle(1.0 + LOSS_GRACE, linked=True) == [] and h.holding == ("r1",)


def test_the_monitor_drops_a_flap_within_the_grace() -> None:
    h = monitor()
    h.lost("r1", 1.0)
    assert h.returned("r1") and h.settle(2.0) == []


def test_the_monitor_never_holds_a_death_it_knows_of() -> None:
    h = monitor(killed=frozenset({"r2", "r3"}))
    h.lost("r3", 1.0)
    h.world_lost(1.01)  # our link went at the same moment
    assert not h.lost("r2", 1.02) and h.lost("r1", 1.02)
    assert h.holding == ("r1",)
    assert nodes(h.settle(1.0 + LOSS_GRACE)) == ["r3", "r2"]

"""Contract-net rules: award by roles, conflicts between auctions, GRR, deferral by basis."""

from __future__ import annotations

from agent.auction import Round, missing_roles
from agent.events import PeerMessage
from protocol.messages import Auction, Award, Bid, Join, NoBid, Role

from agent_kit import bodies, dwell_mission, started_core, task


def test_award_fills_every_role_with_the_cheapest_bidders():
    m = dwell_mission(task("t", "x", 1, 1), fleet="a = 3\nb = 2")  # r1..r3 have x, r4 r5 have y
    roles = (Role(caps=("x",), count=2), Role(caps=("y",), count=1))
    r = Round("t", "t.r1.1", roles, (0, 1), 1.0, {"r1", "r2", "r3", "r4", "r5"})
    for robot, cost in (("r1", 5.0), ("r2", 1.0), ("r3", 2.0), ("r4", 9.0), ("r5", 3.0)):
        r.record_bid(robot, cost)
    members = r.award(m, {"r1", "r2", "r3", "r4", "r5"})
    assert {(mb.robot, mb.role) for mb in members} == {("r2", 0), ("r3", 0), ("r5", 1)}


def test_award_is_none_when_a_role_cannot_be_filled_and_ties_go_to_the_lower_id():
    m = dwell_mission(task("t", "x", 1, 1), fleet="a = 3\nb = 1")
    roles = (Role(caps=("x",), count=2), Role(caps=("y",), count=1))
    r = Round("t", "t.r1.1", roles, (0, 1), 1.0, {"r1", "r2", "r3", "r4"})
    r.record_bid("r2", 1.0)
    r.record_bid("r3", 1.0)
    r.record_bid("r1", 1.0)
    assert r.award(m, {"r1", "r2", "r3", "r4"}) is None  # nobody for y
    r.record_bid("r4", 0.0)
    assert [mb.robot for mb in r.award(m, {"r1", "r2", "r3", "r4"})] == ["r1", "r2", "r4"]


def test_round_completes_when_every_alive_suitable_robot_answered():
    r = Round("t", "a", (Role(caps=("x",), count=1),), (0,), 5.0, {"r2", "r3"})
    assert not r.complete({"r1", "r2", "r3"})
    r.record_no_bid("r2")
    assert not r.complete({"r1", "r2", "r3"})
    assert r.complete({"r1", "r2"})  # r3 died: nobody left to wait for


def test_missing_roles_keep_task_role_indices():
    m = dwell_mission(
        '[[tasks]]\nid = "t"\ntype = "dwell"\nduration = 1\n'
        'roles = [{caps = ["x"], count = 2}, {caps = ["y"], count = 1}]\n')
    roles, idx = missing_roles(m.task_by_id["t"], [0, 1])
    assert idx == (1,) and roles[0].caps == ("y",) and roles[0].count == 1


def _auction(task_id: str, aid: str, cost: float, roles=None, basis: float = 0.0) -> Auction:
    return Auction(task=task_id, auction_id=aid, roles=roles or (Role(caps=("x",), count=2),),
                   deadline=1.0, cost=cost, basis=basis)


def test_two_auctions_for_one_task_the_lower_cost_wins_and_the_other_withdraws():
    m = dwell_mission(task("t", "x", 2, 3), fleet="a = 3")
    lead, first = started_core(m, "r1")  # r1 and r2 are matched to t; the lower id leads
    mine = [a for a in bodies(first, Auction) if not a.cancel]
    assert [a.task for a in mine] == ["t"]
    _, second = started_core(m, "r2")
    assert not [a for a in bodies(second, Auction)]  # r2 waits for its lead's call
    # a cheaper auction for the same task arrives: r1 cancels its own and bids in that one
    out = lead.handle(PeerMessage(0.0, "r3", _auction("t", "t.r3.1", cost=0.0)))
    assert [a.auction_id for a in bodies(out, Auction) if a.cancel] == [mine[0].auction_id]
    assert [b.auction_id for b in bodies(out, Bid)] == ["t.r3.1"]


def test_a_costlier_competing_auction_is_ignored_by_the_winner():
    m = dwell_mission(task("t", "x", 2, 3), fleet="a = 3")
    core, first = started_core(m, "r1")
    mine = [a for a in bodies(first, Auction) if not a.cancel][0]
    out = core.handle(PeerMessage(0.0, "r3", _auction("t", "t.r3.1", cost=mine.cost + 5)))
    assert not [a for a in bodies(out, Auction) if a.cancel]
    assert not bodies(out, Bid)


def test_ties_between_auctions_go_to_the_lower_robot_id():
    from agent.coalition import auction_order
    assert auction_order(3.0, "r2") < auction_order(3.0, "r10")  # natural order of ids
    assert auction_order(2.0, "r9") < auction_order(3.0, "r1")  # cost first
    m = dwell_mission(task("t", "x", 2, 3), fleet="a = 3")
    core, first = started_core(m, "r1")
    mine = [a for a in bodies(first, Auction) if not a.cancel][0]
    out = core.handle(PeerMessage(0.0, "r3", _auction("t", "t.r3.1", cost=mine.cost)))
    assert not [a for a in bodies(out, Auction) if a.cancel]  # same cost: r1 < r3 keeps it


def test_greatest_resource_requirement_first_between_different_tasks():
    m = dwell_mission(task("a", "x", 2, 3) + task("b", "x", 3, 3) + task("c", "x", 2, 3),
                      fleet="a = 3")
    core, first = started_core(m, "r1", strategy="greedy")
    own = [a for a in bodies(first, Auction) if not a.cancel]
    assert [a.task for a in own] == ["a"]  # nearest (all equal): lowest task id
    # an auction for a task needing as many robots, and ordered after r1's own (costlier),
    # does not pull r1 away from its own ...
    out = core.handle(PeerMessage(0.0, "r3", _auction("c", "c.r3.1", cost=own[0].cost + 1)))
    assert [nb.reason for nb in bodies(out, NoBid)] == ["busy"]
    # ... one needing more robots does (Greatest Resource Requirement first)
    roles3 = (Role(caps=("x",), count=3),)
    out = core.handle(PeerMessage(0.0, "r3", _auction("b", "b.r3.1", cost=0.0, roles=roles3)))
    assert [a.auction_id for a in bodies(out, Auction) if a.cancel] == [own[0].auction_id]
    assert [bd.auction_id for bd in bodies(out, Bid)] == ["b.r3.1"]


def test_equal_requirements_yield_to_the_auction_order_so_nobody_holds_out():
    m = dwell_mission(task("a", "x", 2, 3) + task("c", "x", 2, 3), fleet="a = 3")
    core, first = started_core(m, "r1", strategy="greedy")
    own = [a for a in bodies(first, Auction) if not a.cancel][0]
    cheaper = _auction("c", "c.r3.1", cost=own.cost - 1.0)
    out = core.handle(PeerMessage(0.0, "r3", cheaper))
    assert [a.auction_id for a in bodies(out, Auction) if a.cancel] == [own.auction_id]
    assert [bd.auction_id for bd in bodies(out, Bid)] == ["c.r3.1"]


def test_a_call_decided_on_newer_world_facts_waits_for_them():
    m = dwell_mission(task("t0", "x", 1, 1) + task("t", "x", 2, 3, ("t0",)), fleet="a = 3")
    core, _ = started_core(m, "r3")
    out = core.handle(PeerMessage(0.1, "r1", _auction("t", "t.r1.1", cost=0.0, basis=5.0)))
    assert not bodies(out, Bid) and not bodies(out, NoBid)  # held back
    from agent.events import WorldTask
    from protocol.messages import TaskEvent
    out = core.handle(WorldTask(0.2, TaskEvent(task="t0", state="achieved", progress=1.0), 5.0))
    assert bodies(out, Bid) or bodies(out, NoBid)  # answered once it knows what r1 knew


def test_an_award_makes_members_join_and_the_coalition_starts_when_all_are_ready():
    m = dwell_mission(task("t", "x", 2, 3), fleet="a = 2")
    core, _ = started_core(m, "r2")
    award = Award(task="t", auction_id="t.r1.1",
                  members=(Member_(robot="r1"), Member_(robot="r2")))
    out = core.handle(PeerMessage(0.0, "r1", award))
    joins = bodies(out, Join)
    assert joins and joins[0].ready  # zero travel: ready at once
    from protocol.messages import Command
    assert not bodies(out, Command)  # r1 has not said it is ready: no start yet
    out = core.handle(PeerMessage(0.0, "r1", Join(task="t", auction_id="t.r1.1", role=0,
                                                  ready=True)))
    assert [c.kind for c in bodies(out, Command)] == ["dwell"]


def Member_(robot: str, role: int = 0, cost: float = 0.0):
    from protocol.messages import Member
    return Member(robot=robot, role=role, cost=cost)


def test_a_coalition_the_world_saw_working_is_never_withdrawn_for_a_newer_one():
    # Views diverged (one robot's link was cut and it took a task it believed freed): the
    # coalition holding the task's object keeps it, whatever the costs; the other withdraws.
    from agent.events import WorldTask
    from protocol.messages import Leave, TaskEvent
    m = dwell_mission(task("t", "x", 1, 30), fleet="a = 3")
    worker, _ = started_core(m, "r1")  # one robot suffices: r1 begins at once
    own = worker.b.live_coalition("t")
    worker.handle(WorldTask(0.5, TaskEvent(task="t", state="started", progress=0.0,
                                           robots=("r1",)), 0.5))
    assert own is not None and own.state == "executing"
    cheaper = Award(task="t", auction_id="t.r3.1", members=(Member_(robot="r2", cost=0.0),))
    out = worker.handle(PeerMessage(1.0, "r3", cheaper))
    assert not bodies(out, Leave) and worker.b.live_coalition("t") is own
    # the newcomer, hearing the world count r1 on the task, withdraws from its coalition
    newcomer, _ = started_core(m, "r2")
    newcomer.handle(PeerMessage(1.0, "r3", cheaper))
    assert newcomer.b.live_coalition("t").auction_id == "t.r3.1"
    out = newcomer.handle(WorldTask(1.1, TaskEvent(task="t", state="progress", progress=0.1,
                                                   robots=("r1",)), 1.1))
    assert [lv.reason for lv in bodies(out, Leave)] == ["withdrawn"]
    assert newcomer.b.live_coalition("t") is None


def test_a_coalition_beaten_only_in_our_view_comes_back_when_the_winner_was_dead():
    # r2 took the task because r3 had died, but r3's death reaches r5 after r2's award: for a
    # moment r5 prefers r3's (cheaper) coalition. Once it hears of the death, r2's is the one.
    from agent.events import PeerLost, WorldTask
    from protocol.messages import TaskEvent
    m = dwell_mission(task("t", "x", 1, 30) + task("u", "x", 1, 30), fleet="a = 5")
    r5, _ = started_core(m, "r5")
    first = Award(task="t", auction_id="t.r3.1", members=(Member_(robot="r3", cost=1.0),))
    r5.handle(PeerMessage(0.0, "r3", first))
    second = Award(task="t", auction_id="t.r2.1", members=(Member_(robot="r2", cost=5.0),))
    r5.handle(PeerMessage(0.2, "r2", second))
    assert r5.b.live_coalition("t").auction_id == "t.r3.1"
    r5.handle(PeerLost(0.3, "r3"))
    assert r5.b.live_coalition("t") is None  # r2 may have withdrawn as well, for all we know
    r5.handle(WorldTask(0.5, TaskEvent(task="t", state="started", progress=0.0,
                                       robots=("r2",)), 0.5))  # ... but the world counts it
    back = r5.b.live_coalition("t")
    assert back is not None and back.auction_id == "t.r2.1" and set(back.members) == {"r2"}
    assert back.state == "executing"

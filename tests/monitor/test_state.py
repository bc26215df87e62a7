"""The reducer (monitor.state.MissionState) on message sequences, snapshots and event logs."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from missions.psplib import DATA_DIR, parse_sm, to_mission
from monitor.events import EventLog
from monitor.invariants import check
from monitor.state import LOSS_GRACE, REJOIN_SETTLE, TASK_STATES, MissionState
from monitor.view import render
from muster.sim.engine import SimOptions, Simulation
from agent.strategy import CoreConfig
from protocol.codec import decode, encode, make_envelope
from protocol.messages import (Auction, Intent, Member, Role, Snapshot, Status, TaskBelief,
                               WorldState, RobotState)
from tests.monitor.statekit import Wire, award, join, leave, smoke, task_event

W0 = 1000.0


def fresh(log: EventLog | None = None) -> tuple[MissionState, Wire]:
    state = MissionState(smoke(), log=log or EventLog())
    for i, node in enumerate(("r1", "r2", "r3", "world")):
        state.on_liveliness(node, True, W0 + i * 0.01)
    return state, Wire()


def states(state: MissionState) -> dict[str, str]:
    return {t: state.task_state(t) for t in state.tasks}


def test_task_states_follow_the_dag_and_the_coalitions():
    s, w = fresh()
    assert states(s) == {"push-box": "active", "carry-can": "active", "look": "waiting",
                         "meet": "waiting"}
    assert s.waits_on("meet") == ("carry-can", "look")
    s.on_message(w.env("r2", Intent(task="carry-can", cost=3.0), 0.1), W0 + 0.1)
    s.on_message(w.env("r3", Auction(task="push-box", auction_id="p1", cost=2.0, deadline=1.0,
                                     roles=(Role(caps=("push",), count=1),)), 0.1), W0 + 0.1)
    assert s.task_state("push-box") == "auctioned" and s.task_state("carry-can") == "auctioned"
    s.on_message(w.env("r3", award("push-box", "p1", "r3"), 0.5), W0 + 0.5)
    s.on_message(w.env("r3", join("push-box", "p1", ready=True), 0.6), W0 + 0.6)
    assert s.task_state("push-box") == "forming"
    assert s.coalitions[0].ready == {"r3"} and s.coalitions[0].roles == {"r3": 0}
    s.on_message(w.env("world", task_event("push-box", "started", "r3"), 1.0), W0 + 1.0)
    assert s.task_state("push-box") == "executing" and s.tasks["push-box"].start == 1.0
    s.on_message(w.env("world", task_event("push-box", "achieved", "r3", progress=1.0), 4.0),
                 W0 + 4.0)
    assert states(s) == {"push-box": "achieved", "carry-can": "auctioned", "look": "active",
                         "meet": "waiting"}
    assert s.waits_on("meet") == ("carry-can", "look") and s.achieved == 1
    assert s.tasks["push-box"].end == 4.0 and s.coalitions == []
    assert [f.flag for f in s.feed if f.kind == "task_achieved"] == ["achieved"]


def test_a_death_frees_the_task_and_its_reassignment_is_flagged():
    s, w = fresh()
    s.on_message(w.env("r1", award("meet", "m1", "r1", "r2"), 1.0), W0 + 1)
    s.on_liveliness("r2", False, W0 + 2)
    s.tick(W0 + 2 + LOSS_GRACE)  # (no message came: a loss is committed after its grace)
    assert s.robots["r2"].alive is False
    assert s.coalitions_of("meet")[0].members == {"r1"}
    assert s.feed[-1].flag == "death" and "r2" in s.feed[-1].text
    s.on_message(w.env("r1", award("meet", "m1.b", "r1", "r3", coalition="m1"), 3.0), W0 + 3)
    assert s.observer.reallocations == 1
    assert s.coalitions_of("meet")[0].members == {"r1", "r3"}  # the leader's coalition, grown
    assert s.feed[-1].flag == "realloc" and "r1, r3" in s.feed[-1].text
    s.on_message(w.env("r1", leave("meet", "m1", "disband"), 4.0), W0 + 4)
    assert s.coalitions_of("meet") == [] and s.task_state("meet") == "waiting"
    assert s.observer.freed == {"meet": 4.0}  # freed again: a new award counts as reassignment


def deaths(s: MissionState) -> list[str]:
    return [e["robot"] for e in s.log.events if e["kind"] == "robot_dead"]


def test_a_cut_of_our_own_link_is_not_a_team_death():
    """All tokens vanish at once (robots before or after the world, in any order, over several
    polls), then come back: no robot_dead, and the robots stay alive in the picture."""
    s, _ = fresh()
    for node in ("r1", "r2"):
        s.on_liveliness(node, False, W0 + 5)
    s.tick(W0 + 5.05)  # the world's loss comes a poll later
    for node in ("world", "r3"):
        s.on_liveliness(node, False, W0 + 5.1)
    s.tick(W0 + 5.1)
    s.reconcile_alive(set(), W0 + 6)  # the router unreachable: nobody answers
    s.tick(W0 + 9)
    assert deaths(s) == [] and all(r.alive for r in s.robots.values())
    for node in ("world", "r2", "r1", "r3"):
        s.on_liveliness(node, True, W0 + 9.5)
    s.tick(W0 + 9.5 + REJOIN_SETTLE)
    assert deaths(s) == [] and all(r.alive for r in s.robots.values())
    assert s.resync_due  # the monitor process then rebuilds from `get snapshot/*`
    assert [e for e in s.log.events if e["kind"] == "robot_alive"][3:] == []  # none again


def test_a_reconciliation_while_tokens_come_back_after_a_cut_kills_nobody():
    """A router restarted: the world's token is back, the robots' follow one by one, and the
    periodic liveliness read of that moment misses those still on their way."""
    s, _ = fresh()
    for node in ("world", "r1", "r2", "r3"):
        s.on_liveliness(node, False, W0 + 5)
    s.on_liveliness("world", True, W0 + 6)
    s.on_liveliness("r1", True, W0 + 6.1)
    s.reconcile_alive({"world", "r1"}, W0 + 6.5)
    assert deaths(s) == []
    for node in ("r2", "r3"):
        s.on_liveliness(node, True, W0 + 7)
    s.tick(W0 + 6 + REJOIN_SETTLE)
    s.reconcile_alive({"world", "r1", "r2", "r3"}, W0 + 6 + REJOIN_SETTLE + 1)
    assert deaths(s) == [] and all(r.alive for r in s.robots.values())


def test_what_was_achieved_during_a_cut_is_recovered_from_the_snapshots():
    s, _ = fresh()
    for node in ("world", "r1", "r2", "r3"):
        s.on_liveliness(node, False, W0 + 5)
    assert not s.resync_due
    for node in ("world", "r1", "r2", "r3"):
        s.on_liveliness(node, True, W0 + 6)
    assert s.resync_due
    world = Snapshot(node="world", role="world", time=8.0, tasks=(
        TaskBelief(task="push-box", state="achieved", start=1.0, end=7.0),))
    assert s.rebuild([world], W0 + 6.1) >= 1
    done = [e for e in s.log.events if e["kind"] == "task_achieved"]
    assert [(e["task"], e["t"], e.get("recovered")) for e in done] == [("push-box", 7.0, True)]


def test_a_robot_that_does_not_come_back_after_a_cut_died():
    s, _ = fresh()
    for node in ("world", "r1", "r2"):
        s.on_liveliness(node, False, W0 + 5)
    s.on_liveliness("world", True, W0 + 6)
    s.on_liveliness("r1", True, W0 + 6.1)
    s.tick(W0 + 6.2)
    assert deaths(s) == []  # r2's token may still be on its way
    s.tick(W0 + 6 + REJOIN_SETTLE)
    assert deaths(s) == ["r2"] and s.robots["r2"].alive is False and s.robots["r1"].alive


def test_held_losses_wait_for_the_world_however_long_it_stays_away():
    s, _ = fresh()
    for node in ("r3", "world", "r1"):
        s.on_liveliness(node, False, W0 + 5)
    s.tick(W0 + 5 + 600)  # a cut of ten minutes is still a cut
    assert deaths(s) == []
    s.on_liveliness("world", True, W0 + 606)
    s.on_liveliness("r1", True, W0 + 606.2)
    s.tick(W0 + 606 + REJOIN_SETTLE)
    assert deaths(s) == ["r3"]  # the one that did not come back with the world


def test_a_death_alone_counts_at_once_and_before_the_next_message():
    s, w = fresh()
    s.on_liveliness("r2", False, W0 + 2)
    s.on_message(w.env("r1", award("meet", "m1", "r1", "r3"), 2.0), W0 + 2.01)
    kinds = [e["kind"] for e in s.log.events]
    assert deaths(s) == ["r2"] and kinds.index("robot_dead") < kinds.index("award")
    s.on_liveliness("r1", False, W0 + 2.5)  # no traffic after it: counted after the grace
    s.tick(W0 + 2.5 + LOSS_GRACE / 2)
    assert deaths(s) == ["r2"]
    s.tick(W0 + 2.5 + LOSS_GRACE)
    assert deaths(s) == ["r2", "r1"]
    s.on_liveliness("r1", True, W0 + 2.9)
    s.reconcile_alive({"r1", "world"}, W0 + 3)  # the network's word, the world in it
    assert deaths(s) == ["r2", "r1", "r3"]


def test_robots_follow_status_and_world_state():
    s, w = fresh()
    s.on_message(w.env("r2", Status(robot="r2", x=1.0, y=2.0, theta=0.0, battery=500.0,
                                    state="travelling", task="carry-can", role=0,
                                    strategy="dptss"), 0.5), W0 + 0.5)
    r2 = s.robots["r2"]
    assert (r2.x, r2.y, r2.battery, r2.state, r2.task, r2.role) == \
        (1.0, 2.0, 500.0, "travelling", "carry-can", 0)
    assert r2.capabilities == ("grip", "push") and r2.last_heard == W0 + 0.5
    s.on_message(w.env("world", WorldState(time=2.0, speed=10.0, robots=(
        RobotState(id="r2", x=3.0, y=4.0, theta=1.0, battery=450.0, stopped=True),)), 2.0),
        W0 + 1.0)
    assert (r2.x, r2.y, r2.battery, r2.stopped) == (3.0, 4.0, 450.0, True)
    s.tick(W0 + 1.5)  # the sim clock runs on at the world's speed, for a bounded while
    assert s.sim_time == 7.0 and s.speed == 10.0
    s.tick(W0 + 100.0)
    assert s.sim_time == 2.0 + 2.0 * 10.0


def test_a_late_world_state_does_not_hold_the_sim_clock_back():
    """A world/state overtaken by a newer one is not the clock's base (as for the agents'
    clock, protocol.worldclock): from it, the sim time stood still until it caught up."""
    s, w = fresh()
    s.on_message(w.env("world", WorldState(time=10.0, speed=1.0), 10.0), W0 + 1.0)
    s.on_message(w.env("world", WorldState(time=9.0, speed=1.0), 9.0), W0 + 1.5)
    s.tick(W0 + 2.5)
    assert s.sim_time == 11.5


def test_message_rates_over_a_sliding_window():
    s, w = fresh()
    for i in range(50):  # 10 per second for 5 s
        s.on_message(w.env("r1", Status(robot="r1", x=0.0, y=0.0, theta=0.0, battery=1.0,
                                        state="idle"), i * 0.1), W0 + 0.1 + i * 0.1)
    assert abs(s.rates()["status"] - 10.0) < 1.5
    s.tick(W0 + 30.0)
    assert s.rates() == {} and s.messages["status"] == 50


def test_rebuild_from_agent_and_world_snapshots():
    s = MissionState(smoke(), log=EventLog())
    world = Snapshot(node="world", role="world", time=6.0, tasks=(
        TaskBelief(task="push-box", state="achieved", start=1.0, end=4.0),
        TaskBelief(task="look", state="started", start=5.0)))
    agent = Snapshot(node="r3", role="agent", time=6.0, alive=("r3", "world"),
                     status=(Status(robot="r3", x=5.0, y=8.0, theta=0.0, battery=300.0,
                                    state="executing", task="look", role=0),),
                     tasks=(TaskBelief(task="look", state="executing", auction_id="look.r3.2",
                                       coalition=(Member(robot="r3", role=0, cost=1.0),),
                                       start=5.0),))
    n = s.rebuild([agent, world], W0)
    assert states(s) == {"push-box": "achieved", "carry-can": "active", "look": "executing",
                         "meet": "waiting"}
    assert n == 3 and s.sim_time == 6.0
    recovered = [e["kind"] for e in s.log.events if e.get("recovered")]
    assert recovered == ["task_achieved", "award", "task_started"]
    assert s.coalitions[0].leader == "r3" and s.robots["r3"].task == "look"
    assert s.robots["r3"].alive is True  # believed, until liveliness says otherwise
    assert s.tasks["look"].start == 5.0 and s.tasks["push-box"].end == 4.0
    s.rebuild([agent, world], W0 + 1)  # asking twice recovers nothing twice
    assert len([e for e in s.log.events if e.get("recovered")]) == 3


def _j301_with_kills() -> tuple[Simulation, list[dict]]:
    m = to_mission(parse_sm(DATA_DIR / "j30" / "j301_1.sm"))
    sim = Simulation(m, SimOptions(kills=(("r1", 5.0), ("r20", 12.0)),
                                   config=CoreConfig(status_period=0)))
    r = sim.run()
    return sim, r.events


def test_resuming_a_log_rebuilds_the_observer_and_relogs_nothing():
    sim, events = _j301_with_kills()
    live = sim.observer
    s = MissionState(sim.m, log=EventLog())
    s.resume(events)
    o = s.observer
    assert o.achieved == live.achieved and o.reallocations == live.reallocations >= 1
    assert o.alive == live.alive and o.dead == live.dead == {"r1", "r20"}
    assert o.messages == live.messages and o.freed == live.freed
    assert {a: (c.members, c.executing, c.closed) for a, c in o.coalitions.items()} == \
        {a: (c.members, c.executing, c.closed) for a, c in live.coalitions.items()}
    done = tuple(TaskBelief(task=t, state="achieved", end=at) for t, at in live.achieved.items())
    s.rebuild([Snapshot(node="world", role="world", time=99.0, tasks=done)], W0, restart=True)
    assert s.log.events == [] and s.achieved == len(sim.m.tasks)
    assert len(s.feed) == s.feed.maxlen  # the feed shows the log's tail


def test_restart_closes_coalitions_that_no_agent_confirms():
    m = smoke()
    old = EventLog()
    old.add(0, "run_start", mission="smoke", strategy="dptss", robots=["r1", "r2", "r3"], seed=0)
    old.add(1, "award", task="carry-can", auction_id="c1", auctioneer="r1", members=["r1"])
    old.add(2, "task_started", task="carry-can", auction_id="c1", robots=["r1"])
    s = MissionState(m, log=EventLog())
    s.resume(old.events)
    snap = Snapshot(node="r2", role="agent", time=8.0, tasks=(TaskBelief(
        task="carry-can", state="executing", auction_id="carry-can.r2.4", start=7.0,
        coalition=(Member(robot="r2", role=0, cost=1.0),)),))
    s.rebuild([snap], W0, restart=True)
    assert [(e["kind"], e["auction_id"]) for e in s.log.events] == [
        ("task_interrupted", "c1"), ("award", "carry-can.r2.4"),
        ("task_started", "carry-can.r2.4")]
    assert check(old.events + s.log.events, None) == []
    assert [c.auction_id for c in s.coalitions] == ["carry-can.r2.4"]


def test_the_served_snapshot_is_a_valid_protocol_message():
    s, w = fresh()
    s.on_message(w.env("r1", award("meet", "m1", "r1", "r2"), 1.0), W0 + 1)
    s.on_message(w.env("r1", Status(robot="r1", x=1.0, y=1.0, theta=0.0, battery=9.0,
                                    state="forming", task="meet"), 1.0), W0 + 1)
    snap = s.to_snapshot()
    env = make_envelope("monitor", 1, snap, s.sim_time, W0)
    assert decode(encode(env)).body == snap
    by_task = {tb.task: tb for tb in snap.tasks}
    assert by_task["meet"].state == "forming" and by_task["meet"].auction_id == "m1"
    assert [m.robot for m in by_task["meet"].coalition] == ["r1", "r2"]
    assert set(snap.alive) == {"r1", "r2", "r3", "world"} and snap.status[0].robot == "r1"


TASKS = ("push-box", "carry-can", "look", "meet")
ROBOTS = ("r1", "r2", "r3")
step = st.one_of(
    st.tuples(st.just("award"), st.sampled_from(TASKS), st.sampled_from(ROBOTS),
              st.integers(0, 3), st.lists(st.sampled_from(ROBOTS), min_size=1, max_size=3)),
    st.tuples(st.just("join"), st.sampled_from(TASKS), st.sampled_from(ROBOTS),
              st.integers(0, 3), st.booleans()),
    st.tuples(st.just("leave"), st.sampled_from(TASKS), st.sampled_from(ROBOTS),
              st.integers(0, 3), st.sampled_from(("disband", "yield", "done"))),
    st.tuples(st.just("world"), st.sampled_from(TASKS),
              st.sampled_from(("started", "progress", "achieved", "interrupted", "blocked")),
              st.lists(st.sampled_from(ROBOTS), max_size=2)),
    st.tuples(st.just("live"), st.sampled_from(ROBOTS), st.booleans()),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(step, max_size=40))
def test_any_message_sequence_keeps_the_picture_consistent(steps):
    s, w = fresh()
    done = 0
    for i, stp in enumerate(steps):
        t, wall = float(i), W0 + i
        kind = stp[0]
        if kind == "award":
            _, task, robot, n, members = stp
            s.on_message(w.env(robot, award(task, f"{task}.{robot}.{n}",
                                            *dict.fromkeys(members)), t), wall)
        elif kind == "join":
            _, task, robot, n, ready = stp
            s.on_message(w.env(robot, join(task, f"{task}.{robot}.{n}", ready=ready), t), wall)
        elif kind == "leave":
            _, task, robot, n, reason = stp
            s.on_message(w.env(robot, leave(task, f"{task}.{robot}.{n}", reason), t), wall)
        elif kind == "world":
            _, task, state, robots = stp
            s.on_message(w.env("world", task_event(task, state, *dict.fromkeys(robots)), t),
                         wall)
        else:
            _, robot, alive = stp
            s.on_liveliness(robot, alive, wall)
        assert all(s.task_state(t) in TASK_STATES for t in s.tasks)
        assert s.achieved >= done  # an achievement is never lost
        done = s.achieved
        for c in s.coalitions:
            assert not c.closed and c.task not in s.observer.achieved
    snap = s.to_snapshot()
    assert decode(encode(make_envelope("monitor", 1, snap, s.sim_time, W0))).body == snap
    render(s)


def test_a_recovered_coalition_is_led_by_the_lowest_id_in_the_agents_order():
    """With ten robots or more, byte-wise order (r10 < r2) and the agents' natural order
    (r2 < r10) disagree; the monitor follows the agents (protocol.order)."""
    from missions.fleet import with_fleet_size

    s = MissionState(with_fleet_size(smoke(), 12), log=EventLog())
    members = (Member(robot="r10", role=0, cost=1.0), Member(robot="r2", role=0, cost=1.0))
    agent = Snapshot(node="r10", role="agent", time=6.0, alive=("r10", "r2", "world"),
                     tasks=(TaskBelief(task="meet", state="assembling", auction_id="meet-x",
                                       coalition=members),))
    s.rebuild([agent], W0)
    assert [c.leader for c in s.coalitions] == ["r2"]


def test_a_copy_of_a_message_is_not_counted_twice_nor_a_copied_achievement_logged_twice():
    log = EventLog()
    s, w = fresh(log)
    done = w.env("world", task_event("push-box", "achieved", "r3", progress=1.0), 4.0)
    s.on_message(done, W0 + 4.0)
    s.on_message(done, W0 + 4.5)  # the same envelope again (a duplicate on the network)
    assert s.duplicates == 1
    assert [e["task"] for e in log.events if e["kind"] == "task_achieved"] == ["push-box"]
    assert check(log.events) == []


def test_the_worlds_late_report_of_an_achievement_recovered_from_a_snapshot_is_not_a_second():
    from monitor.observer import Observer

    log = EventLog()
    obs = Observer(log, ("r1", "r2", "r3"))
    assert obs.recover_achieved(46.0, "push-box")  # back from a cut: a snapshot says so
    obs.on_message(50.8, "world", task_event("push-box", "achieved", "r1", progress=1.0))
    assert [e["t"] for e in log.events if e["kind"] == "task_achieved"] == [46.0]
    obs.on_message(60.0, "world", task_event("push-box", "achieved", "r1", progress=1.0))
    assert len([e for e in log.events if e["kind"] == "task_achieved"]) == 2  # a real second


def test_boxes_and_items_are_logged_as_they_move_turn_and_change_hands():
    from monitor.observer import Observer
    from protocol.messages import ObjectState

    log = EventLog()
    obs = Observer(log, ("r1", "r2", "r3"))

    def world(t: float, x: float, theta: float = 0.0, held: str = "") -> None:
        obs.on_message(t, "world", WorldState(time=t, objects=(
            ObjectState(id="box", x=x, y=1.0, theta=theta, held_by=held),)))

    world(0.0, 1.0)
    world(1.0, 1.1)  # moved too little: no record
    world(2.0, 1.5)
    world(2.2, 2.0)  # too soon after the last
    world(3.0, 2.0, theta=0.5)  # a box that spins where it is
    world(3.1, 2.0, theta=0.5, held="r2")  # picked up: at once
    recs = [(e["t"], e["x"], e["theta"], e["held_by"]) for e in log.events
            if e["kind"] == "object"]
    assert recs == [(0.0, 1.0, 0.0, ""), (2.0, 1.5, 0.0, ""), (3.0, 2.0, 0.5, ""),
                    (3.1, 2.0, 0.5, "r2")]
    assert obs.objects["box"] == (3.1, 2.0, 1.0, 0.5, "r2")


def test_a_task_taken_over_before_the_death_was_seen_counts_as_reassigned():
    """The spare robot heard the kill first and took the post; the monitor, served last on a
    busy machine, saw its award before the death (relay, 6 robots, two kills)."""
    s, w = fresh()
    s.on_message(w.env("r2", award("look", "l1", "r2"), 1.0), W0 + 1)
    s.on_message(w.env("r3", award("look", "l2", "r3"), 2.1), W0 + 2.1)
    assert s.observer.reallocations == 0
    s.on_liveliness("r2", False, W0 + 2.2)
    s.tick(W0 + 2.2 + LOSS_GRACE)
    again = [e for e in s.log.events if e["kind"] == "reassigned"]
    assert [(e["task"], e["auction_id"], e["robots"]) for e in again] == [("look", "l2", ["r3"])]
    assert s.observer.reallocations == 1 and "look" not in s.observer.freed
    assert check(s.log.events, smoke()) == []


def test_a_world_start_that_overtook_its_award_still_starts_the_coalition():
    """The world's `started` and the award travel on different keys (different pumps): under
    load the world's event came first, and the coalition was never logged as started."""
    s, w = fresh()
    s.on_message(w.env("world", task_event("look", "started", "r1", progress=0.1), 7.0), W0 + 7)
    s.on_message(w.env("r1", award("look", "look.r1.2", "r1"), 6.0), W0 + 7.1)
    started = [e for e in s.log.events if e["kind"] == "task_started"]
    assert [(e["task"], e["auction_id"]) for e in started] == [("look", "look.r1.2")]
    s.on_message(w.env("world", task_event("look", "progress", "r1", progress=0.5), 8.0), W0 + 8)
    assert len([e for e in s.log.events if e["kind"] == "task_started"]) == 1  # once
    # a coalition formed after its predecessor's robots left is not started by their news
    s.on_message(w.env("world", task_event("carry-can", "started", "r2"), 9.0), W0 + 9)
    s.on_message(w.env("r3", award("carry-can", "c.r3.1", "r3"), 9.5), W0 + 9.5)
    assert not [e for e in s.log.events if e["kind"] == "task_started"
                and e["task"] == "carry-can"]


def test_a_robot_the_run_killed_is_dead_even_during_a_cut_of_our_own_link():
    """Two kills of a short run fell in a cut of the monitor's own link (a loaded machine):
    held until the robots' tokens came back or the settle time passed, they were never logged
    and the run's deaths went unchecked. A robot the run itself killed is dead whatever the
    link does; a robot that merely vanished in the cut is still held."""
    s, w = fresh()
    s.killed("r2", W0 + 1.0)
    s.on_liveliness("world", False, W0 + 1.01)  # our link goes: every token vanishes
    for node in ("r1", "r2", "r3"):
        s.on_liveliness(node, False, W0 + 1.02)
    s.tick(W0 + 1.02 + LOSS_GRACE)
    assert deaths(s) == ["r2"]
    s.on_liveliness("world", True, W0 + 1.5)
    for node in ("r1", "r3"):
        s.on_liveliness(node, True, W0 + 1.6)
    s.tick(W0 + 1.6 + REJOIN_SETTLE)
    assert deaths(s) == ["r2"]
    s.on_liveliness("r2", True, W0 + 10.0)  # revived: a later cut holds it like the others
    s.on_liveliness("world", False, W0 + 11.0)
    s.on_liveliness("r2", False, W0 + 11.01)
    s.tick(W0 + 11.01 + LOSS_GRACE)
    assert deaths(s) == ["r2"]

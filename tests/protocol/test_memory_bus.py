"""The memory bus beyond the contract: simulated clock, seeded faults, kill semantics."""

from __future__ import annotations

import pytest

from protocol import messages as m
from protocol.memory_bus import MemoryNetwork

MISSION = "mem"


def intent(i: int) -> m.Intent:
    return m.Intent(task="t1", cost=float(i))


def run_scenario(seed: int, **faults) -> list[tuple]:
    """Three nodes chatting for a while on a lossy network; returns everything observed."""
    net = MemoryNetwork(seed=seed, **faults)
    buses = [net.bus(f"r{i}", MISSION) for i in range(3)]
    log: list[tuple] = []
    for bus in buses:
        bus.subscribe(bus.keys.all(), lambda key, env, me=bus.node: log.append(
            (round(net.now, 9), me, key, env.seq, env.body.cost)))
        bus.watch_liveliness(lambda node, alive, me=bus.node: log.append((me, node, alive)))
        bus.declare_token()
    for step in range(200):
        buses[step % 3].publish(intent(step), sim_time=net.now)
        if step == 150:
            net.kill("r2")
        net.deliver_due(net.now + 0.001)
        for bus in buses:
            bus.poll()
    while (t := net.next_delivery_time()) is not None:
        net.deliver_due(t)
        for bus in buses:
            bus.poll()
    return log


FAULTS = dict(latency=(0.001, 0.02), loss=0.1, duplicate=0.05, reorder=0.1)


def test_same_seed_same_run_other_seed_other_run():
    first = run_scenario(42, **FAULTS)
    assert len(first) > 300
    assert run_scenario(42, **FAULTS) == first
    assert run_scenario(43, **FAULTS) != first


def test_deliveries_wait_for_their_time_and_come_in_time_order():
    net = MemoryNetwork(seed=1, latency=(0.01, 0.05))
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    arrivals: list[tuple[float, float]] = []
    b.subscribe(b.keys.all(), lambda k, env: arrivals.append((net.now, env.body.cost)))
    for i in range(100):
        a.publish(intent(i))
    assert net.deliver_due(0.0099) == 0 and b.poll() == 0
    first = net.next_delivery_time()
    assert first is not None and 0.01 <= first <= 0.05
    while (t := net.next_delivery_time()) is not None:
        assert t >= net.now
        net.deliver_due(t)
        b.poll()
    times = [t for t, _ in arrivals]
    assert len(arrivals) == 100 and times == sorted(times)
    assert all(0.01 <= t <= 0.05 for t in times)
    assert [c for _, c in arrivals] != sorted(c for _, c in arrivals)  # latency spread reorders


def test_constant_latency_keeps_publish_order():
    net = MemoryNetwork(latency=0.02)
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    got: list[float] = []
    b.subscribe(b.keys.all(), lambda k, env: got.append(env.body.cost))
    for i in range(20):
        a.publish(intent(i))
    assert net.next_delivery_time() == pytest.approx(0.02)
    net.deliver_due(0.02)
    assert b.poll() == 20 and got == [float(i) for i in range(20)]


def test_poll_with_timeout_moves_the_clock_to_the_next_arrival_only():
    net = MemoryNetwork(latency=0.5)
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    got: list = []
    b.subscribe(b.keys.all(), lambda k, env: got.append(net.now))
    a.publish(intent(1))
    assert b.poll(0.1) == 0 and net.now == 0.0  # nothing due within 0.1 s: clock unchanged
    assert b.poll(1.0) == 1 and got == [0.5]
    with pytest.raises(ValueError):
        net.now = 0.25  # time never goes back
    net.now = 2.0
    assert net.now == 2.0


N = 4000


def _send_many(**faults) -> tuple[MemoryNetwork, list[m.Envelope]]:
    net = MemoryNetwork(seed=5, **faults)
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    got: list[m.Envelope] = []
    b.subscribe(b.keys.all(), lambda k, env: got.append(env))
    for i in range(N):
        a.publish(intent(i))
    net.flush()
    b.poll()
    return net, got


def test_loss_rate_matches_the_parameter():
    net, got = _send_many(loss=0.2)
    assert abs(len(got) / N - 0.8) < 0.03
    assert net.stats.lost + len(got) == N


def test_duplicate_rate_matches_and_duplicates_share_a_sequence_number():
    net, got = _send_many(duplicate=0.1)
    seqs = [env.seq for env in got]
    assert abs((len(got) - N) / N - 0.1) < 0.02
    assert len(set(seqs)) == N and len(seqs) - len(set(seqs)) == net.stats.duplicated


def test_reorder_rate_matches_the_parameter():
    net = MemoryNetwork(seed=9, reorder=0.1, reorder_window=0.05)
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    got: list[int] = []
    b.subscribe(b.keys.all(), lambda k, env: got.append(env.seq))
    for _ in range(N):
        a.publish(intent(0))
    while (t := net.next_delivery_time()) is not None:
        net.deliver_due(t)
        b.poll()
    assert sorted(got) == list(range(1, N + 1))
    # With every message sent at t=0, the delayed ones arrive after all the others.
    overtaken = sum(1 for i, s in enumerate(got) if s < max(got[:i], default=0))
    assert abs(overtaken / N - 0.1) < 0.02
    assert abs(net.stats.reordered / N - 0.1) < 0.02


def test_probabilities_and_latency_are_checked():
    for bad in (dict(loss=1.5), dict(duplicate=-0.1), dict(latency=(0.2, 0.1)),
                dict(latency=-1.0), dict(reorder_window=-1.0)):
        with pytest.raises(ValueError):
            MemoryNetwork(**bad)


def test_kill_loses_the_token_silences_the_node_and_stops_its_receiving():
    net = MemoryNetwork(seed=3, latency=0.01)
    victim, mon = net.bus("r1", MISSION), net.bus("monitor", MISSION)
    events: list = []
    heard_by_victim: list = []
    heard_by_mon: list = []
    mon.watch_liveliness(lambda node, alive: events.append((node, alive)))
    victim.subscribe(victim.keys.all(), lambda k, env: heard_by_victim.append(env))
    mon.subscribe(mon.keys.all(), lambda k, env: heard_by_mon.append(env.sender))
    victim.declare_queryable(victim.keys.snapshot("r1"),
                             lambda k, p: [m.Snapshot(node="r1", role="agent", time=0.0)])
    victim.declare_token()
    in_flight = victim.publish(intent(1))  # sent before the crash: still arrives
    mon.publish(m.Status(robot="monitor", x=0, y=0, theta=0, battery=1, state="idle"))
    assert net.kill("r1") == 1 and not victim.alive
    victim.publish(intent(2))  # into the void, and no error: a dead process does not know
    while (t := net.next_delivery_time()) is not None:
        net.deliver_due(t)
        mon.poll()
        assert victim.poll() == 0
    assert heard_by_victim == []
    # r1's in-flight intent and the monitor's own status arrive, then the death notice
    # (both it and the token loss travel the same path; the loss was sent after).
    assert heard_by_mon == ["r1", "monitor"] and in_flight.seq == 1
    assert events == [("r1", True), ("r1", False)]
    assert mon.get(mon.keys.snapshot_all()) == [] and mon.alive_nodes() == set()
    assert net.kill("r1") == 0
    revived = net.bus("r1", MISSION)  # a restarted process
    revived.declare_token()
    net.flush()
    mon.poll()
    assert events[-1] == ("r1", True) and mon.alive_nodes() == {"r1"}


def test_two_buses_of_one_node_hold_one_token_until_both_are_gone():
    net = MemoryNetwork()
    mon = net.bus("monitor", MISSION)
    events: list = []
    mon.watch_liveliness(lambda node, alive: events.append((node, alive)))
    old, new = net.bus("r1", MISSION), net.bus("r1", MISSION)
    old.declare_token()
    new.declare_token()
    old.close()
    net.flush()
    mon.poll()
    assert events == [("r1", True)]
    new.close()
    net.flush()
    mon.poll()
    assert events == [("r1", True), ("r1", False)]


def test_missions_are_separate():
    net = MemoryNetwork()
    a, b = net.bus("r1", "alpha"), net.bus("r2", "beta")
    events: list = []
    got: list = []
    b.watch_liveliness(lambda node, alive: events.append(node))
    b.subscribe(b.keys.all(), lambda k, env: got.append(env))
    a.declare_token()
    a.publish(intent(1))
    net.flush()
    b.poll()
    assert events == [] and got == [] and b.alive_nodes() == set()


def test_messages_published_by_handlers_wait_for_a_later_poll():
    net = MemoryNetwork()
    a = net.bus("r1", MISSION)
    costs: list[float] = []

    def again(key, env):  # a handler that republishes what it hears, forever
        costs.append(env.body.cost)
        a.publish(intent(int(env.body.cost) + 1))

    a.subscribe(a.keys.intent("t1", "r1"), again)
    a.publish(intent(0))
    assert [a.poll(), a.poll(), a.poll()] == [1, 1, 1]  # each poll ends; no livelock
    assert costs == [0.0, 1.0, 2.0]


def test_a_sample_reaches_the_subscriptions_declared_when_it_was_published():
    """Routing happens at publish, as at a router: a subscription declared while the sample is
    in flight does not get it, one undeclared in flight does not either, and a bus's matching
    subscriptions each get it once, in declaration order."""
    net = MemoryNetwork(seed=1, latency=0.01)
    a, b = net.bus("r1", MISSION), net.bus("r2", MISSION)
    got: list[str] = []
    b.subscribe(b.keys.all(), lambda k, env: got.append("all"))
    gone = b.subscribe(b.keys.family_all("intent"), lambda k, env: got.append("gone"))
    b.subscribe(b.keys.family_all("intent"), lambda k, env: got.append("intent"))
    a.publish(intent(1))
    b.subscribe(b.keys.all(), lambda k, env: got.append("late"))
    gone.undeclare()
    net.deliver_due(0.01)
    b.poll()
    assert got == ["all", "intent"]
    a.publish(intent(2))  # the next sample is routed to the late subscription too
    net.deliver_due(0.02)
    b.poll()
    assert got == ["all", "intent", "all", "intent", "late"]

"""The Zenoh bus and `muster router` as real processes on 127.0.0.1 (all marked `zenoh`)."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import pytest

from protocol import messages as m
from protocol.bus import BusError
from protocol.zenoh_bus import ZenohBus
from protocol.zenoh_receive import WAKE
from tests.helpers.procs import REPO, free_endpoint, free_port, start_router

pytestmark = pytest.mark.zenoh

MISSION = "zb"


def run_muster(*args: str, timeout: float = 20.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "muster", *args], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout)


def pump(bus, until, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not until():
        if time.monotonic() > deadline:
            return False
        bus.poll(0.05)
    return True


# -- the router process ---------------------------------------------------------------------


def test_router_prints_one_readiness_line_and_stops_on_sigterm(procs):
    router = start_router(procs)
    assert router.endpoint.startswith("tcp/127.0.0.1:") and len(router.zid) >= 16
    with ZenohBus("r1", MISSION, router.endpoint) as bus:
        assert bus.router_connected()
    router.child.terminate()
    started = time.monotonic()
    assert router.child.wait(5) == 0
    assert time.monotonic() - started < 3.0
    ready = [line for line in router.child.stdout_lines if line.startswith("ROUTER_READY")]
    assert ready == [f"ROUTER_READY {router.endpoint} {router.zid}\n"]


def test_router_stops_on_sigint(procs):
    router = start_router(procs)
    router.child.signal(signal.SIGINT)
    assert router.child.wait(5) == 0


def test_router_port_in_use_is_an_error_for_people(procs):
    router = start_router(procs)
    result = run_muster("router", "--listen", router.endpoint)
    assert result.returncode == 2
    assert "address already in use" in result.stderr and "Traceback" not in result.stderr
    assert "ROUTER_READY" not in result.stdout


@pytest.mark.parametrize("endpoint", ["tcp/127.0.0.1", "tcp/127.0.0.1:99999", "carrier/x:1",
                                      "127.0.0.1:7447"])
def test_router_bad_endpoint_is_an_error_for_people(endpoint):
    result = run_muster("router", "--listen", endpoint)
    assert result.returncode == 2
    assert "bad endpoint" in result.stderr and "Traceback" not in result.stderr


def test_router_reads_a_config_file_and_reports_its_errors(procs, tmp_path):
    endpoint = free_endpoint()
    good = tmp_path / "router.json5"
    good.write_text(f'{{ listen: {{ endpoints: ["{endpoint}"] }} }}\n')
    child = procs.python("-m", "muster", "router", "--config", str(good),
                         ready=r"^ROUTER_READY (\S+)")
    assert child.match.group(1) == endpoint
    bad = tmp_path / "bad.json5"
    bad.write_text("{ no_such_section: 1 }\n")
    result = run_muster("router", "--config", str(bad))
    assert result.returncode == 2 and str(bad) in result.stderr
    assert "Traceback" not in result.stderr


# -- the bus ----------------------------------------------------------------------------------


def test_no_router_is_a_bus_error():
    with pytest.raises(BusError, match="cannot connect"):
        ZenohBus("r1", MISSION, f"tcp/127.0.0.1:{free_port()}", connect_timeout_ms=200)
    with pytest.raises(BusError, match="bad endpoint"):
        ZenohBus("r1", MISSION, "tcp/nowhere")


def test_router_loss_is_told_apart_from_deaths_and_the_bus_reconnects(procs):
    router = start_router(procs)
    with ZenohBus("monitor", MISSION, router.endpoint) as mon, \
            ZenohBus("r1", MISSION, router.endpoint) as r1:
        events: list[tuple[str, bool]] = []
        mon.watch_liveliness(lambda node, alive: events.append((node, alive)))
        r1.declare_token()
        assert pump(mon, lambda: ("r1", True) in events)
        router.child.kill()
        assert router.child.wait(5) == -signal.SIGKILL
        assert pump(mon, lambda: ("r1", False) in events)
        # so r1 is not known dead: the router is gone (the transport closes within moments of
        # the tokens' loss; wait for it rather than race it)
        assert pump(mon, lambda: not mon.router_connected())
        # A router restarted on the same endpoint: clients reconnect and tokens come back.
        start_router(procs, router.endpoint)
        assert pump(mon, lambda: events[-1] == ("r1", True), timeout=10.0)
        assert mon.router_connected()
        assert mon.alive_nodes() == {"r1"}


def test_alive_nodes_repairs_a_watcher_view(router):
    with ZenohBus("monitor", MISSION, router) as mon, ZenohBus("r1", MISSION, router) as r1:
        events: list[tuple[str, bool]] = []
        watcher = mon.watch_liveliness(lambda node, alive: events.append((node, alive)))
        r1.declare_token()
        assert pump(mon, lambda: ("r1", True) in events)
        watcher.known.add("ghost")  # as if the DELETE of a dead node had been missed
        assert mon.alive_nodes() == {"r1"}
        assert pump(mon, lambda: ("ghost", False) in events)
        assert events == [("r1", True), ("ghost", False)]


def test_latest_only_telemetry_does_not_stall_other_subscriptions(router):
    with ZenohBus("world", MISSION, router) as world, ZenohBus("monitor", MISSION, router) as mon:
        statuses: list[m.Envelope] = []
        telemetry = mon.subscribe(mon.keys.world_state(), lambda k, e: None, latest_only=True)
        mon.subscribe(mon.keys.status("world"), lambda k, e: statuses.append(e))
        assert world.wait_subscribers(world.keys.world_state(), "world_state")
        assert world.wait_subscribers(world.keys.status("world"), "status")
        for i in range(3000):  # far more than zenoh's 256-sample callback queue
            world.publish(m.WorldState(time=float(i)))
        world.publish(m.Status(robot="world", x=0, y=0, theta=0, battery=1, state="idle"))
        assert pump(mon, lambda: len(statuses) == 1)
        assert telemetry.arrived > 0


def test_a_process_that_never_closes_its_bus_still_exits(procs, router):
    child = procs.python("-m", "tests.helpers.bus_child", "r5", MISSION, router, "--no-close",
                         ready="CHILD_READY r5")
    assert child.wait(10) == 0


def test_a_bus_process_exits_cleanly_on_sigterm(procs, router):
    child = procs.python("-m", "tests.helpers.bus_child", "r6", MISSION, router,
                         ready="CHILD_READY r6")
    child.terminate()
    assert child.wait(5) == 0


def test_poll_returns_when_a_signal_handler_outlasts_its_timeout(router):
    """A signal that lands in poll's wait, with a handler running past the deadline, must not
    turn the wait into "forever": with CPython 3.11's SimpleQueue it did, and the world, whose
    SIGTERM came at that instant, never left its loop."""
    main = threading.get_ident()
    with ZenohBus("n1", MISSION, router) as bus:
        # The handler's sleep is the condition under test: it ends after poll's 50 ms deadline.
        previous = signal.signal(signal.SIGUSR2, lambda *_: time.sleep(0.15))
        interrupt = threading.Timer(0.01, signal.pthread_kill, (main, signal.SIGUSR2))
        rescue = threading.Timer(5.0, bus._queue.put, ((WAKE,),))  # ends a hang, if any
        try:
            interrupt.start()
            rescue.start()
            started = time.monotonic()
            assert bus.poll(timeout=0.05) == 0
            elapsed = time.monotonic() - started
        finally:
            interrupt.cancel()
            rescue.cancel()
            signal.signal(signal.SIGUSR2, previous)
    assert 0.15 <= elapsed < 2.0, elapsed


def test_shared_memory_is_off_in_every_config_muster_builds(tmp_path):
    """Zenoh's shared-memory pool (16 MB per process, mapped by every local receiver)."""
    import json

    from protocol.zenoh_config import client_config, router_config

    off = json.loads(client_config("tcp/127.0.0.1:7447").get_json("transport/shared_memory"))
    assert off["enabled"] is False
    assert json.loads(router_config().get_json("transport/shared_memory/enabled")) is False
    on = tmp_path / "router.json5"
    on.write_text("{ transport: { shared_memory: { enabled: true } } }\n")
    assert json.loads(router_config(config_file=str(on)).get_json(
        "transport/shared_memory/enabled")) is False


# -- the receive path ----------------------------------------------------------------------


class _HeldChannel:
    """A zenoh channel stand-in holding `items`: the pump's first `recv` gets the first,
    `try_recv` the others, then None (empty); iteration ends after one round."""

    def __init__(self, items: list) -> None:
        self.items = list(items)
        self.rounds = 0

    def __iter__(self):
        while self.items and self.rounds == 0:
            self.rounds += 1
            yield self.items.pop(0)

    def try_recv(self):
        return self.items.pop(0) if self.items else None


def test_a_pump_moves_what_its_channel_holds_in_one_go():
    """One queue item, one GIL hand-over per burst instead of one per sample."""
    from protocol.zenoh_receive import PUMP_BATCH, _start_pump

    got: list[list] = []
    held = _HeldChannel(list(range(PUMP_BATCH + 5)))
    _start_pump("test", held, lambda item: got.append([item]), "n", got.append).join(5)
    assert got == [list(range(PUMP_BATCH))]  # (the rest waits for the next round)


def test_a_burst_arrives_whole_and_in_order_through_the_pumps(router):
    with ZenohBus("r1", MISSION, router) as rx, ZenohBus("r2", MISSION, router) as tx:
        seen: list[int] = []
        sub = rx.subscribe(rx.keys.family_all("status"), lambda k, e: seen.append(e.seq))
        assert tx.wait_subscribers(tx.keys.status("r2"), "status")
        body = m.Status(robot="r2", x=0.0, y=0.0, theta=0.0, battery=1.0, state="idle",
                        strategy="dptss")
        sent = [tx.publish(body).seq for _ in range(500)]
        assert pump(rx, lambda: len(seen) == 500, 20.0)
        assert seen == sent and sub.arrived == 500 and rx.stats.received["status"] == 500

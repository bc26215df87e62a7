"""`muster bench bus`: messages per second through the in-memory bus (what `muster sim` pays).

One node publishes `Bid`s; `--receivers` nodes subscribe to the whole mission. Every publish is
encoded (the codec validates by decoding), every delivery is decoded once per packet and checked
by each receiver (protocol.inbound), and the simulated clock advances 10 ms every 100 messages.

    muster bench bus --messages 100000 --receivers 10 --json bus.json
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors


@dataclass(frozen=True)
class BusBenchResult:
    messages: int
    receivers: int
    faults: bool
    seconds: float
    publishes_per_s: float
    deliveries_per_s: float
    delivered: int


def run_bus_bench(messages: int, receivers: int, faults: bool) -> BusBenchResult:
    from protocol.memory_bus import MemoryNetwork
    from protocol.messages import Bid

    params = dict(latency=(0.001, 0.01), loss=0.01, duplicate=0.01, reorder=0.01) if faults else {}
    net = MemoryNetwork(seed=1, **params)
    sender = net.bus("r0", "bench")
    buses = [net.bus(f"s{i}", "bench") for i in range(receivers)]
    delivered = [0]

    def count(key, env) -> None:
        delivered[0] += 1

    for bus in buses:
        bus.subscribe(bus.keys.all(), count)
    bodies = [Bid(task=f"t{i % 50}", auction_id="a1", role=0, cost=float(i))
              for i in range(messages)]
    start = time.perf_counter()
    for i, body in enumerate(bodies):
        sender.publish(body, sim_time=net.now)
        if i % 100 == 99:
            net.deliver_due(net.now + 0.01)
            for bus in buses:
                bus.poll()
    net.flush()
    for bus in buses:
        bus.poll()
    seconds = time.perf_counter() - start
    return BusBenchResult(messages, receivers, faults, round(seconds, 3),
                          round(messages / seconds), round(delivered[0] / seconds), delivered[0])


def bus(
    messages: int = typer.Option(100_000, "--messages", min=1, max=10_000_000),
    receivers: int = typer.Option(10, "--receivers", min=1, max=1000),
    faults: bool = typer.Option(False, "--faults", help="1% loss/dup/reorder, 1-10 ms latency."),
    json_path: Optional[Path] = typer.Option(None, "--json", help="Write the figures as JSON."),
) -> None:
    """Throughput of the in-memory bus: publishes/s and deliveries/s (codec included).

    Example: muster bench bus --messages 100000 --receivers 10
    """
    with user_errors():
        run_bus_bench(min(messages, 2000), receivers, faults)  # warm-up: caches, allocator
        r = run_bus_bench(messages, receivers, faults)
        print(f"memory bus: {r.messages} publishes to {r.receivers} receivers"
              f"{' with faults' if r.faults else ''} in {r.seconds:.2f} s\n"
              f"{'publishes/s':>14} {'deliveries/s':>14}\n"
              f"{r.publishes_per_s:>14,.0f} {r.deliveries_per_s:>14,.0f}")
        if json_path is not None:
            try:
                json_path.write_text(json.dumps(asdict(r), indent=2) + "\n")
            except OSError as exc:
                raise UsageError(f"cannot write {json_path}: {exc.strerror}") from None


def register(bench_app: typer.Typer) -> None:
    bench_app.command("bus")(bus)

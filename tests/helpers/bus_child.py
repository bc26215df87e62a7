"""A child process holding a ZenohBus, for tests that need a node to die for real.

    python -m tests.helpers.bus_child NODE MISSION ENDPOINT [--no-close]

Opens `ZenohBus(NODE, MISSION, ENDPOINT)`, declares its liveliness token, subscribes to the
mission (so it owns zenoh callbacks, as an agent would), prints `CHILD_READY <node>` and waits for
SIGTERM, then closes the bus and exits 0. With `--no-close` it returns from main without closing
(the bus is left to the interpreter's exit), to check that such a process still exits.
"""

from __future__ import annotations

import signal
import sys
import threading


def main(argv: list[str]) -> int:
    node, mission, endpoint = argv[:3]
    from protocol.zenoh_bus import ZenohBus

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    bus = ZenohBus(node, mission, endpoint)
    bus.declare_token()
    bus.subscribe(bus.keys.all(), lambda key, env: None)
    bus.watch_liveliness(lambda n, alive: None)
    print(f"CHILD_READY {node}", flush=True)
    if "--no-close" in argv:
        return 0
    try:
        while not stop.is_set():
            bus.poll(0.2)
    finally:
        bus.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

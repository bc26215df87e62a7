"""A scripted node for monitor tests: answers `get snapshot/<node>` and publishes on command.

    python -m tests.monitor.fake_node NODE MISSION ENDPOINT ROLE

Declares its liveliness token, serves `snapshot/<NODE>` (a Snapshot of ROLE "agent" or
"world", empty until told otherwise), prints `CHILD_READY <node>`, then reads JSON commands,
one per stdin line, and answers each with `OK <n>` once done:

    {"snapshot": {...Snapshot fields...}}                  replace the served snapshot
    {"publish": "award", "body": {...}, "sim_time": 1.5}   publish one message
    {"wait_subscriber": "task", "key": "<full key>"}       wait until someone subscribes
    {"get": "snapshot/monitor"}                           print `GOT <json list of bodies>`

Bodies are plain JSON maps, converted by the protocol's reference decoder. It exits 0 on
SIGTERM or end of input.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
from dataclasses import asdict
from typing import Any


def _tuples(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(_tuples(x) for x in v)
    if isinstance(v, dict):
        return {k: _tuples(x) for k, x in v.items()}
    return v


def body(type_name: str, fields: dict) -> Any:
    from protocol.messages import BODY_BY_TYPE
    from protocol.validate import check_map

    return check_map(BODY_BY_TYPE[type_name], _tuples(fields))


def main(argv: list[str]) -> int:
    node, mission, endpoint, role = argv[:4]
    from protocol.messages import Snapshot
    from protocol.zenoh_bus import ZenohBus

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    current = [Snapshot(node=node, role=role, time=0.0)]
    bus = ZenohBus(node, mission, endpoint)
    lock = threading.Lock()
    try:
        bus.declare_queryable(bus.keys.snapshot(node), lambda _k, _p: [current[0]])
        bus.declare_token()
        print(f"CHILD_READY {node}", flush=True)
        for n, line in enumerate(sys.stdin, 1):
            cmd = json.loads(line)
            with lock:
                if "snapshot" in cmd:
                    current[0] = body("snapshot", cmd["snapshot"])
                elif "publish" in cmd:
                    bus.publish(body(cmd["publish"], cmd["body"]),
                                sim_time=float(cmd.get("sim_time", 0.0)))
                elif "wait_subscriber" in cmd:
                    if not bus.wait_subscribers(cmd["key"], cmd["wait_subscriber"], 10.0):
                        print(f"NO_SUBSCRIBER {n}", flush=True)
                        continue
                elif "get" in cmd:
                    replies = bus.get(f"{bus.keys.prefix}/{cmd['get']}", timeout=2.0)
                    print("GOT " + json.dumps([asdict(e.body) for e in replies]), flush=True)
            print(f"OK {n}", flush=True)
    finally:
        bus.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

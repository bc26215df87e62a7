"""A misbehaving node, for `--fault flood:ROBOT@T+D` and `muster bench failover`.

    python -m muster.rogue --connect ENDPOINT --mission ID --as ROBOT --seconds S [--rate N]
                           [--user ROBOT --password-file FILE]

For S wall seconds it listens to the whole mission and sends, round robin at N messages per
second: exact copies of messages it just heard (duplicates), copies of the oldest it holds
(stale), the last few in reverse order (reordered), signing as ROBOT on ROBOT's own keys,
envelopes of protocol major 2 (foreign version) and bytes that are not a valid message
(malformed), and, signing as ROBOT on the status key of another node it heard (a robot, the
world), a valid status (foreign key). Every receiver must drop or tolerate all of it: the
run's invariants hold and its mission is achieved anyway. Prints `ROGUE_DONE` with what it
sent, and exits.

Without an ACL the receivers drop the foreign-key statuses (sender mismatch, counted). In a
secured run (`muster up --secure`) it connects with ROBOT's credentials, a robot turned rogue:
the router refuses its puts on other nodes' keys (the replays and the foreign-key statuses),
so no receiver ever counts a sender mismatch from it.
"""

from __future__ import annotations

import argparse
import itertools
import random
import sys
import time
from collections import deque
from pathlib import Path

import msgpack
import zenoh

from protocol.codec import encode, make_envelope
from protocol.keys import KeyError_, KeySpace, parse_key
from protocol.messages import Status
from protocol.zenoh_config import client_config, init_logging

from .zenoh_access import ZenohAccess, base_config

KINDS = ("duplicate", "stale", "reordered", "foreign_version", "malformed", "foreign_key")


def _malformed(rng: random.Random, robot: str) -> bytes:
    """Bytes that decode to no valid message, of several sorts."""
    choice = rng.randrange(4)
    if choice == 0:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64)))
    if choice == 1:  # a valid header and a body of the wrong shape
        return msgpack.packb({"version": [1, 1], "type": "status", "sender": robot, "seq": 1,
                              "sim_time": 0.0, "wall_time": 0.0, "body": {"x": "north"}})
    if choice == 2:  # truncated
        whole = msgpack.packb({"version": [1, 1], "type": "bid", "sender": robot, "seq": 2,
                               "sim_time": 1.0, "wall_time": 1.0, "body": {}})
        return whole[: len(whole) // 2]
    return msgpack.packb([1, 2, 3])  # not a map


def _foreign(robot: str, seq: int) -> bytes:
    return msgpack.packb({"version": [2, 0], "type": "status", "sender": robot, "seq": seq,
                          "sim_time": 0.0, "wall_time": time.time(),
                          "body": {"robot": robot, "mood": "elsewhere"}})


def _impersonated(robot: str, seq: int) -> bytes:
    """A valid status signed as `robot`, for another robot's key."""
    return encode(make_envelope(robot, seq, Status(robot=robot, x=0.0, y=0.0, theta=0.0,
                                                   battery=1.0, state="idle",
                                                   strategy="rogue"), 0.0, time.time()))


def _other_node(key: str, robot: str) -> str | None:
    """The node that publishes on `key` (a robot, the world), unless it is `robot` itself."""
    try:
        publisher = parse_key(key).publisher
    except KeyError_:
        return None
    return publisher if publisher and publisher != robot else None


def flood(endpoint: str, mission: str, robot: str, seconds: float, rate: float,
          seed: int = 0, access: ZenohAccess = ZenohAccess()) -> dict[str, int]:
    """Send the flood (connecting with `access`); returns how many of each kind went out."""
    init_logging()
    keys = KeySpace(mission)
    rng = random.Random(seed)
    heard: deque[tuple[str, bytes]] = deque(maxlen=512)
    sent = dict.fromkeys(KINDS, 0)
    own = [keys.status(robot), keys.bid("t0", robot), keys.join("t0", robot),
           keys.intent("t0", robot)]
    others: set[str] = set()
    with zenoh.open(client_config(endpoint, base=base_config(access))) as session:
        sub = session.declare_subscriber(keys.all(), zenoh.handlers.RingChannel(256))
        deadline = time.monotonic() + seconds
        seq = itertools.count(1)
        for kind in itertools.cycle(KINDS):
            if time.monotonic() >= deadline:
                break
            while (sample := sub.handler.try_recv()) is not None:
                if sample.kind == zenoh.SampleKind.PUT:
                    heard.append((str(sample.key_expr), sample.payload.to_bytes()))
                    other = _other_node(str(sample.key_expr), robot)
                    if other is not None:
                        others.add(other)
            if kind == "duplicate" and heard:
                session.put(*heard[-1])
            elif kind == "stale" and heard:
                session.put(*heard[0])
            elif kind == "reordered" and len(heard) >= 4:
                for key, data in reversed(list(heard)[-4:]):
                    session.put(key, data)
            elif kind == "foreign_version":
                session.put(rng.choice(own[:1]), _foreign(robot, next(seq)))
            elif kind == "malformed":
                session.put(rng.choice(own), _malformed(rng, robot))
            elif kind == "foreign_key" and others:
                session.put(keys.status(rng.choice(sorted(others))),
                            _impersonated(robot, next(seq)))
            else:
                continue
            sent[kind] += 1
            time.sleep(1.0 / rate)  # pacing the flood, not waiting for anything
        sub.undeclare()
    return sent


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m muster.rogue", description=__doc__.split("\n")[0])
    p.add_argument("--connect", required=True)
    p.add_argument("--mission", required=True, help="mission id (the key prefix)")
    p.add_argument("--as", dest="robot", required=True, help="the robot id it signs as")
    p.add_argument("--seconds", type=float, required=True)
    p.add_argument("--rate", type=float, default=200.0, help="messages per second")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--user", help="username at a router with authentication (a secured run)")
    p.add_argument("--password-file", type=Path, help="the password of --user")
    a = p.parse_args(argv)
    acc = ZenohAccess(user=a.user, password_file=a.password_file)
    sent = flood(a.connect, a.mission, a.robot, a.seconds, a.rate, a.seed, acc)
    print("ROGUE_DONE " + " ".join(f"{k}={v}" for k, v in sent.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

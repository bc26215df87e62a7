"""How samples, liveliness changes and queries get from Zenoh to the bus's queue: pump threads.

Every declaration gets a Zenoh channel handler (filled by Zenoh's own Rust threads, which never
take the GIL) and one daemon Python thread that blocks in the channel's `recv()` (which releases
the GIL) and moves what arrives onto the bus's queue, stamped with its arrival wall time.

Why not callbacks: a Python callback runs under the GIL, so with `Callback(indirect=False)` the
transport's receive task waits for the GIL on every sample. On a busy 2-core machine with 30
agent processes that wait reached the link lease, the process stopped reading its socket, and
its router link was closed: every peer looked dead to it at once (docs/runtime.md, "Link
cuts"). With channels the receive task only pushes into a Rust queue; the pump is just another
thread waiting for the GIL, and the link stays read whatever the Python side is doing.
`indirect=True` callbacks would do the same but with non-daemon threads, which hang the exit of
a process that did not close its session (docs/zenoh.md §8); pumps are daemon threads.

A pump ends when its entity is undeclared (the channel disconnects) or the session closes.

The receivers get what they need of their bus as a `BusLink` (its session, its queue, how to
forget an undeclared receiver, how to encode a reply), so this module does not import the bus.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import zenoh

from .bus import LivelinessHandler, MessageHandler, QueryHandler, Subscription
from .keyexpr import intersects
from .messages import Body

log = logging.getLogger("muster.bus")

ENCODING = zenoh.Encoding("application/msgpack")
MSG, LATEST, LIVE, WAKE, MSGS = 0, 1, 2, 3, 4  # kinds of the items on the bus's queue
# Samples a pump moves in one go: what its channel holds when it wakes, up to this many. A burst
# (an auction's bids, a run's start, a router's return) then costs one wake-up of the pump, one
# GIL hand-over and one queue item instead of one each per sample.
PUMP_BATCH = 256

# Samples a channel holds while its pump waits for the GIL. Past that Zenoh's receive task
# waits (backpressure), so it is sized for a burst far larger than any the protocol makes.
CHANNEL_CAPACITY = 4096


@dataclass(frozen=True)
class BusLink:
    """What the receivers of one bus need of it."""

    node: str  # the bus's node id, for log lines
    session: zenoh.Session
    inbox: queue.Queue[tuple]  # the pumps put what arrives here; the bus's poll() takes it
    # a receiver was undeclared: undeclare its zenoh entity (given) and forget the receiver
    forget: Callable[[Subscription, Any], None]
    reply: Callable[[Body], tuple[str, bytes]]  # a queryable's answer: its key and bytes


def _start_pump(name: str, handler: Any, on_item: Any, node: str,
                on_items: Any = None) -> threading.Thread:
    """A daemon thread feeding what `handler` (a zenoh channel) receives to `on_item`, or, if
    given, everything the channel holds when the pump wakes to `on_items` as one list."""
    def pump() -> None:
        try:
            for item in handler:
                try:
                    if on_items is None:
                        on_item(item)
                    else:
                        on_items(_drain(handler, item))
                except Exception:  # the pump must go on receiving whatever one item does
                    log.exception("%s: %s: handling a received item failed", node, name)
        except Exception:  # the channel went away with the session: nothing more to pump
            pass

    thread = threading.Thread(target=pump, name=f"zenoh-pump {name}", daemon=True)
    thread.start()
    return thread


def _drain(handler: Any, first: Any) -> list[Any]:
    """`first` and what else the channel holds now (without waiting), at most PUMP_BATCH."""
    items = [first]
    while len(items) < PUMP_BATCH:
        more = handler.try_recv()
        if more is None:
            break
        items.append(more)
    return items


class ZenohSubscription(Subscription):
    """A subscriber whose samples a pump moves to the bus's queue (`latest_only`: the newest
    sample per key is kept aside and one queue item says "take the latest of this key")."""

    def __init__(self, link: BusLink, keyexpr: str, handler: MessageHandler,
                 latest_only: bool) -> None:
        self.link, self.keyexpr, self.handler = link, keyexpr, handler
        self.latest_only = latest_only
        self.latest: dict[str, tuple[bytes, float]] = {}
        self.lock = threading.Lock()
        self.active = True
        self.arrived = 0  # samples that reached this subscription
        self.superseded = 0  # latest_only: samples replaced by a newer one before poll()
        # Telemetry keeps only the newest sample even inside Zenoh: a pump that falls behind
        # never makes the transport wait.
        channel = (zenoh.handlers.RingChannel(1) if latest_only
                   else zenoh.handlers.FifoChannel(CHANNEL_CAPACITY))
        self.entity = link.session.declare_subscriber(keyexpr, channel)
        self.thread = _start_pump(keyexpr, self.entity.handler, self.on_sample, link.node,
                                  None if latest_only else self.on_samples)

    def on_samples(self, samples: list[zenoh.Sample]) -> None:
        """A protocol subscription's burst: one queue item for all its samples, in order."""
        wall = time.time()
        put = zenoh.SampleKind.PUT
        batch = [(str(s.key_expr), s.payload.to_bytes(), wall) for s in samples if s.kind == put]
        if batch:
            with self.lock:
                self.arrived += len(batch)
            self.link.inbox.put((MSGS, self, batch))

    def on_sample(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.PUT:
            return
        key, data, wall = str(sample.key_expr), sample.payload.to_bytes(), time.time()
        with self.lock:
            self.arrived += 1
            if self.latest_only:
                fresh = key not in self.latest
                self.superseded += not fresh
                self.latest[key] = (data, wall)
        if not self.latest_only:
            self.link.inbox.put((MSG, self, key, data, wall))
        elif fresh:
            self.link.inbox.put((LATEST, self, key))

    def take_latest(self, key: str) -> tuple[bytes, float] | None:
        with self.lock:
            return self.latest.pop(key, None)

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.link.forget(self, self.entity)


class ZenohWatcher(Subscription):
    """A liveliness subscriber to the tokens on `keyexpr` (with history: the tokens alive now
    are reported too)."""

    def __init__(self, link: BusLink, keyexpr: str, handler: LivelinessHandler) -> None:
        self.link, self.handler = link, handler
        self.known: set[str] = set()
        self.active = True
        self.entity = link.session.liveliness().declare_subscriber(
            keyexpr, zenoh.handlers.FifoChannel(CHANNEL_CAPACITY), history=True)
        self.thread = _start_pump("liveliness", self.entity.handler, self.on_sample, link.node)

    def on_sample(self, sample: zenoh.Sample) -> None:
        node = str(sample.key_expr).rsplit("/", 1)[-1]
        self.link.inbox.put((LIVE, self, node, sample.kind == zenoh.SampleKind.PUT,
                             time.time()))

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.link.forget(self, self.entity)


class ZenohQueryable(Subscription):
    """A queryable answered on its pump thread (the Bus contract: handlers only read immutable
    data); every query is finalised so getters never wait for their timeout."""

    def __init__(self, link: BusLink, keyexpr: str, handler: QueryHandler) -> None:
        self.link, self.keyexpr, self.handler = link, keyexpr, handler
        self.active = True
        self.entity = link.session.declare_queryable(keyexpr,
                                                     zenoh.handlers.FifoChannel(256))
        self.thread = _start_pump(f"queryable {keyexpr}", self.entity.handler, self.on_query,
                                  link.node)

    def on_query(self, query: zenoh.Query) -> None:
        try:
            asked = str(query.key_expr)
            for body in self.handler(asked, str(query.parameters)):
                key, data = self.link.reply(body)
                if intersects(key, asked):
                    query.reply(key, data, encoding=ENCODING)
                else:
                    log.warning("%s: reply on %s does not match query %s; dropped",
                                self.link.node, key, asked)
        except Exception:
            log.exception("%s: queryable %s failed", self.link.node, self.keyexpr)
        finally:
            query.drop()  # finalise now: the getter gets its answer without waiting for timeout

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.link.forget(self, self.entity)

"""The parts of the Zenoh bus that run on zenoh's threads: subscriber, liveliness and query
callbacks, each owned by the handle `ZenohBus` returns for it.

Message and liveliness callbacks only put raw items on the bus's queue (`poll()` does the rest on
the caller's thread) and never raise: an exception in a zenoh callback is printed and swallowed,
so a failure is logged here instead. Query callbacks run the queryable's handler on zenoh's
thread (the Bus contract) and always finalise the query.
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, Any

import zenoh

from .bus import LivelinessHandler, MessageHandler, QueryHandler, Subscription
from .keyexpr import intersects

if TYPE_CHECKING:
    from .zenoh_bus import ZenohBus

log = logging.getLogger("muster.bus")

ENCODING = zenoh.Encoding("application/msgpack")
MSG, LATEST, LIVE, WAKE = 0, 1, 2, 3  # kinds of the items on the bus's queue


class ZenohSubscription(Subscription):
    def __init__(self, bus: "ZenohBus", keyexpr: str, handler: MessageHandler,
                 latest_only: bool) -> None:
        self.bus, self.keyexpr, self.handler = bus, keyexpr, handler
        self.latest_only = latest_only
        self.latest: dict[str, bytes] = {}
        self.lock = threading.Lock()
        self.active = True
        self.entity: Any = None
        self.arrived = 0  # samples that reached this subscription
        self.superseded = 0  # latest_only: samples replaced by a newer one before poll()

    def on_sample(self, sample: zenoh.Sample) -> None:
        # Runs on zenoh's thread: enqueue only, never raise (an exception here is swallowed).
        try:
            if sample.kind != zenoh.SampleKind.PUT:
                return
            key, data = str(sample.key_expr), sample.payload.to_bytes()
            # Local publications run this on the publisher's thread, remote ones on zenoh's.
            with self.lock:
                self.arrived += 1
                if self.latest_only:
                    fresh = key not in self.latest
                    self.superseded += not fresh
                    self.latest[key] = data
            if not self.latest_only:
                self.bus._queue.put((MSG, self, key, data))
            elif fresh:
                self.bus._queue.put((LATEST, self, key))
        except Exception:  # pragma: no cover - defensive, the process must keep receiving
            log.exception("%s: subscriber callback failed", self.bus.node)

    def take_latest(self, key: str) -> bytes | None:
        with self.lock:
            return self.latest.pop(key, None)

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.bus._undeclare(self.entity)
            self.bus._entities.discard(self)


class ZenohWatcher(Subscription):
    def __init__(self, bus: "ZenohBus", handler: LivelinessHandler) -> None:
        self.bus, self.handler = bus, handler
        self.known: set[str] = set()
        self.active = True
        self.entity: Any = None

    def on_sample(self, sample: zenoh.Sample) -> None:
        try:
            node = str(sample.key_expr).rsplit("/", 1)[-1]
            self.bus._queue.put((LIVE, self, node, sample.kind == zenoh.SampleKind.PUT))
        except Exception:  # pragma: no cover
            log.exception("%s: liveliness callback failed", self.bus.node)

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.bus._undeclare(self.entity)
            self.bus._entities.discard(self)


class ZenohQueryable(Subscription):
    def __init__(self, bus: "ZenohBus", keyexpr: str, handler: QueryHandler) -> None:
        self.bus, self.keyexpr, self.handler = bus, keyexpr, handler
        self.active = True
        self.entity: Any = None

    def on_query(self, query: zenoh.Query) -> None:
        try:
            asked = str(query.key_expr)
            for body in self.handler(asked, str(query.parameters)):
                key, data = self.bus._reply_bytes(body)
                if intersects(key, asked):
                    query.reply(key, data, encoding=ENCODING)
                else:
                    log.warning("%s: reply on %s does not match query %s; dropped",
                                self.bus.node, key, asked)
        except Exception:
            log.exception("%s: queryable %s failed", self.bus.node, self.keyexpr)
        finally:
            query.drop()  # finalise now: the getter gets its answer without waiting for timeout

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.bus._undeclare(self.entity)
            self.bus._entities.discard(self)

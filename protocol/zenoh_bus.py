"""The Zenoh bus: one client session to a router (docs/architecture.md §1, docs/zenoh.md §1).

Threading: every declaration receives through a Zenoh channel drained by a daemon pump thread
(`protocol.zenoh_receive`), so Zenoh's receive task never waits for the GIL, however busy this
process is, and no thread can keep the interpreter from exiting. Pumps only put the raw key,
bytes and arrival time on one queue; `poll()` decodes, validates (`protocol.inbound`) and
dispatches on the caller's thread. `latest_only` subscriptions keep the newest sample per key,
so a reader that falls behind on telemetry never holds zenoh's receive path (docs/zenoh.md §6).
Queryable handlers run on their pump thread, as the Bus contract says, and every query is
finalised (`drop()`) so getters never wait for a timeout.

Use the bus as a context manager, or call `close()` in a `finally`.
"""

from __future__ import annotations

import atexit
import itertools
import logging
import queue
import threading
import time
import weakref
from collections.abc import Iterable
from typing import Any

import zenoh

from .bus import (Bus, BusClosed, BusError, BusStats, LivelinessHandler, MessageHandler,
                  QueryHandler, Subscription)
from .codec import encode, make_envelope
from .inbound import Inbound, KeyCache
from .keyexpr import check_keyexpr
from .keys import KeySpace, check_id
from .messages import Body, Envelope
from .qos import QoS, qos_for
from .zenoh_config import DEFAULT_LEASE_MS, client_config, init_logging
from .zenoh_receive import (ENCODING, LATEST, LIVE, MSG, MSGS, WAKE, BusLink, ZenohQueryable,
                            ZenohSubscription, ZenohWatcher)

log = logging.getLogger("muster.bus")

_CONGESTION = {"block": zenoh.CongestionControl.BLOCK, "drop": zenoh.CongestionControl.DROP}
_PRIORITY = {"data": zenoh.Priority.DATA, "data_low": zenoh.Priority.DATA_LOW}
_MAX_PUBLISHERS = 4096  # publishers are cached per key; beyond this the oldest is undeclared
PUMP_JOIN_TIMEOUT = 2.0  # wall s that close() waits, in all, for the pump threads to end

# Buses not closed yet: a process that returns without closing its bus has it closed at exit
# (atexit runs before the interpreter stops its daemon threads, so the pumps end cleanly).
_OPEN: "weakref.WeakSet[ZenohBus]" = weakref.WeakSet()


@atexit.register
def _close_open_buses() -> None:
    for bus in list(_OPEN):
        bus.close()


class ZenohBus(Bus):
    """A node's bus over a Zenoh client session.

    Args:
        node: this node's id (signs every message; the liveliness token is alive/<node>).
        mission: the mission id (key prefix muster/v1/<mission>).
        connect: router endpoint(s), e.g. "tcp/127.0.0.1:7447".
        lease_ms: the link lease this node announces: the router drops a node it has not heard
            from for that long, so a frozen process loses its token after ~0.95 x lease (a
            killed one at once, through the closed connection).
        connect_timeout_ms: how long to wait for a router before giving up.
        base: a Zenoh config underneath muster's settings (credentials, TLS, a config file:
            muster/zenoh_access.py); `connect` may then be empty if it names the router.

    Raises:
        BusError: no router reachable in time, or a bad endpoint.
    """

    def __init__(self, node: str, mission: str, connect: str | Iterable[str], *,
                 lease_ms: int = DEFAULT_LEASE_MS, connect_timeout_ms: int = 5000,
                 base: zenoh.Config | None = None) -> None:
        self.node = check_id(node, "node id")
        self.keys = KeySpace(mission)
        self.stats = BusStats()
        self._inbound = Inbound(self.keys, self.stats, self.node)
        self._seq = itertools.count(1)
        self._stats_lock = threading.Lock()  # replies are counted from zenoh's thread
        # Not queue.SimpleQueue: on CPython 3.11 its get(timeout) waits forever when a signal
        # handler runs past the deadline (the remaining time goes negative, which its lock wait
        # reads as "no timeout"). A SIGTERM at that instant hung the world process at exit.
        # queue.Queue waits on a threading lock, which treats the negative remainder as expired.
        self._queue: queue.Queue[tuple] = queue.Queue()
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._declared: dict[str, QoS] = {}
        self._key_cache = KeyCache(self.keys, self.node)
        self._entities: set[Subscription] = set()
        self._token: zenoh.LivelinessToken | None = None
        self._closed = False
        self.arrival = 0.0  # wall time (time.time) the item being dispatched reached us
        init_logging()
        try:
            config = client_config(connect, lease_ms=lease_ms,
                                   connect_timeout_ms=connect_timeout_ms, base=base)
            self._session = zenoh.open(config)
        except (ValueError, zenoh.ZError) as exc:
            raise BusError(f"node {node!r}: cannot connect to a router at {connect}: "
                           f"{_short(exc)}") from None
        self._link = BusLink(self.node, self._session, self._queue, self._forget,
                             self._reply_bytes)
        _OPEN.add(self)

    # -- Bus -----------------------------------------------------------------------------------

    def publish(self, body: Body, *, sim_time: float = 0.0, key: str | None = None) -> Envelope:
        self._check_open()
        env = make_envelope(self.node, next(self._seq), body, sim_time, time.time())
        if key is None:
            key = self._key_cache.key(body)
        data = encode(env)
        self._publisher(key, env.type).put(data, encoding=ENCODING)
        with self._stats_lock:
            self.stats.published[env.type] += 1
        return env

    def subscribe(self, keyexpr: str, handler: MessageHandler, *,
                  latest_only: bool = False) -> Subscription:
        self._check_open()
        sub = ZenohSubscription(self._link, check_keyexpr(keyexpr), handler, latest_only)
        self._entities.add(sub)
        return sub

    def declare_token(self) -> None:
        self._check_open()
        if self._token is None:
            # Keep the reference: a collected token is undeclared (docs/zenoh.md §4).
            self._token = self._session.liveliness().declare_token(self.keys.alive(self.node))

    def watch_liveliness(self, handler: LivelinessHandler) -> Subscription:
        self._check_open()
        # History: tokens alive now are reported too, and no concurrent join is missed
        # (docs/zenoh.md §4).
        watcher = ZenohWatcher(self._link, self.keys.alive_all(), handler)
        self._entities.add(watcher)
        return watcher

    def declare_queryable(self, keyexpr: str, handler: QueryHandler) -> Subscription:
        self._check_open()
        queryable = ZenohQueryable(self._link, check_keyexpr(keyexpr), handler)
        self._entities.add(queryable)
        return queryable

    def get(self, keyexpr: str, *, params: str = "", timeout: float = 1.0) -> list[Envelope]:
        self._check_open()
        check_keyexpr(keyexpr)
        selector = f"{keyexpr}?{params}" if params else keyexpr
        replies = self._session.get(selector, timeout=timeout,
                                    consolidation=zenoh.ConsolidationMode.NONE)
        out: list[Envelope] = []
        for reply in replies:
            sample = reply.ok
            if sample is None:
                log.debug("%s: get %s: error reply %s", self.node, selector,
                          reply.err.payload.to_string() if reply.err else "?")
                continue
            env = self._inbound.accept(str(sample.key_expr), sample.payload.to_bytes())
            if env is not None:
                out.append(env)
        return out

    def alive_nodes(self, timeout: float = 1.0) -> set[str]:
        """Ask the network which tokens are alive (liveliness().get) and send every watcher the
        events its view is missing; returns the node ids."""
        self._check_open()
        nodes = set()
        for reply in self._session.liveliness().get(self.keys.alive_all(), timeout=timeout):
            if reply.ok is not None:
                nodes.add(str(reply.ok.key_expr).rsplit("/", 1)[-1])
        for entity in list(self._entities):
            if isinstance(entity, ZenohWatcher) and entity.active:
                now = time.time()
                for node in nodes - entity.known:
                    self._queue.put((LIVE, entity, node, True, now))
                for node in entity.known - nodes:
                    self._queue.put((LIVE, entity, node, False, now))
        return nodes

    def router_connected(self) -> bool:
        if self._closed:
            return False
        try:
            return bool(self._session.info.routers_zid())
        except zenoh.ZError:
            return False

    def poll(self, timeout: float = 0.0) -> int:
        if self._closed:
            return 0
        try:
            first = self._queue.get(timeout=timeout) if timeout > 0 else self._queue.get_nowait()
        except queue.Empty:
            return 0
        dispatched = self._dispatch(first)
        # Only what is queued now, so a flood cannot keep poll() from returning.
        for _ in range(self._queue.qsize()):
            if self._closed:
                break
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            dispatched += self._dispatch(item)
        return dispatched

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._queue.put((WAKE,))  # a poll() blocked in another thread returns now
        entities = list(self._entities)
        for entity in entities:
            entity.undeclare()
        # The pumps leave their channels now; wait for them, since a pump still inside zenoh
        # when the interpreter finalises aborts the process ("exception not rethrown").
        deadline = time.monotonic() + PUMP_JOIN_TIMEOUT
        for entity in entities:
            thread = getattr(entity, "thread", None)
            if thread is not None and thread is not threading.current_thread():
                thread.join(max(0.0, deadline - time.monotonic()))
        _OPEN.discard(self)
        if self._token is not None:
            self._undeclare(self._token)
            self._token = None
        for publisher in self._publishers.values():
            self._undeclare(publisher)
        self._publishers.clear()
        try:
            self._session.close()
        except zenoh.ZError as exc:
            log.warning("%s: closing the zenoh session: %s", self.node, _short(exc))

    # -- zenoh-only ----------------------------------------------------------------------------

    def declared_qos(self, key: str) -> QoS | None:
        """The QoS of the publisher declared for `key` (None before the first publish)."""
        return self._declared.get(key)

    def wait_subscribers(self, key: str, type_name: str, timeout: float = 5.0) -> bool:
        """Wait until some subscriber matches `key` (the publisher's matching status); True if
        one does. Useful right after a peer subscribed, before its declaration reached us."""
        return _wait_matching(self._publisher(key, type_name), timeout)

    def wait_queryable(self, keyexpr: str, timeout: float = 5.0) -> bool:
        """Wait until some queryable matches `keyexpr`; True if one does."""
        self._check_open()
        querier = self._session.declare_querier(check_keyexpr(keyexpr))
        try:
            return _wait_matching(querier, timeout)
        finally:
            self._undeclare(querier)

    @property
    def session(self) -> zenoh.Session:
        """The underlying session (tests and tools; do not close it yourself)."""
        return self._session

    # -- internals -----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise BusClosed(f"bus of node {self.node!r} is closed")

    def _publisher(self, key: str, type_name: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            qos = qos_for(type_name)
            publisher = self._session.declare_publisher(
                key, encoding=ENCODING, congestion_control=_CONGESTION[qos.congestion],
                priority=_PRIORITY[qos.priority], express=qos.express)
            if len(self._publishers) >= _MAX_PUBLISHERS:
                oldest = next(iter(self._publishers))
                self._undeclare(self._publishers.pop(oldest))
                self._declared.pop(oldest, None)
            self._publishers[key] = publisher
            self._declared[key] = qos
        return publisher

    def _forget(self, receiver: Subscription, entity: Any) -> None:
        """`receiver` was undeclared: its zenoh `entity` goes, and the bus forgets it."""
        self._undeclare(entity)
        self._entities.discard(receiver)

    def _reply_bytes(self, body: Body) -> tuple[str, bytes]:
        env = make_envelope(self.node, next(self._seq), body, 0.0, time.time())
        with self._stats_lock:
            self.stats.published[env.type] += 1
        return self.keys.for_body(self.node, body), encode(env)

    def _dispatch(self, item: tuple) -> int:
        kind = item[0]
        if kind == MSGS:  # a pump's burst, in arrival order
            _, sub, batch = item
            dispatched = 0
            for key, data, wall in batch:
                if self._closed or not sub.active:
                    break
                env = self._inbound.accept(key, data)
                if env is not None:
                    self.arrival = wall
                    sub.handler(key, env)
                    dispatched += 1
            return dispatched
        if kind == MSG:
            _, sub, key, data, wall = item
        elif kind == LATEST:
            _, sub, key = item
            latest = sub.take_latest(key)
            if latest is None:
                return 0
            data, wall = latest
        elif kind == LIVE:
            _, watcher, node, alive, wall = item
            if not watcher.active or alive == (node in watcher.known):
                return 0
            (watcher.known.add if alive else watcher.known.discard)(node)
            self.arrival = wall
            watcher.handler(node, alive)
            return 1
        else:
            return 0
        if not sub.active:
            return 0
        env = self._inbound.accept(key, data)
        if env is None:
            return 0
        self.arrival = wall
        sub.handler(key, env)
        return 1

    def _undeclare(self, entity: Any) -> None:
        if entity is None:
            return
        try:
            entity.undeclare()
        except zenoh.ZError:
            pass  # already gone with the session


def _wait_matching(entity: Any, timeout: float) -> bool:
    """Wait until a publisher's or querier's matching status is true (bounded by `timeout`)."""
    # (The stubs say `matching_status` is a bool; at run time it is a MatchingStatus object.)
    if entity.matching_status.matching:
        return True
    matched = threading.Event()

    def on_status(status: zenoh.MatchingStatus) -> None:
        if status.matching:
            matched.set()

    listener = entity.declare_matching_listener(zenoh.handlers.Callback(on_status,
                                                                        indirect=False))
    try:
        return entity.matching_status.matching or matched.wait(timeout)
    finally:
        try:
            listener.undeclare()
        except zenoh.ZError:
            pass


def _short(exc: BaseException) -> str:
    """A zenoh error without its Rust source location ('... at /root/.cargo/...rs:61.')."""
    text = str(exc)
    cut = text.find(" at /")
    return text[:cut] if cut > 0 else text


"""The in-memory bus: many nodes in one process, on a simulated clock (`muster sim`, tests).

A publish is encoded with the real codec, and every receiver runs the same acceptance code as on
Zenoh (`protocol.inbound`); the bytes are decoded once per packet and the verdict shared, which is
equivalent because decoding is a pure function. The network model (latency, loss, duplication,
reordering, liveliness) is described in `protocol.memory_network`; `MemoryNetwork` here is that
network with the factory of its buses.

Time is driven by the caller:

    net = MemoryNetwork(seed=1, latency=(0.001, 0.005), loss=0.01)
    a, b = net.bus("r1", "m"), net.bus("r2", "m")
    ...
    while (t := net.next_delivery_time()) is not None:
        net.deliver_due(t)          # arrivals move into the receivers' inboxes
        for bus in (a, b):
            bus.poll()              # handlers run here
"""

from __future__ import annotations

import itertools
import logging
from collections import deque
from collections.abc import Sequence

from .bus import (Bus, BusClosed, BusStats, LivelinessHandler, MessageHandler, QueryHandler,
                  Subscription)
from .codec import decode, encode, make_envelope
from .errors import ProtocolError
from .inbound import Inbound, KeyCache
from .keyexpr import check_keyexpr, intersects
from .keys import KeySpace, check_id
from .memory_network import LATEST, LIVE, MSG, Network, NetworkStats, Packet
from .messages import Body, Envelope
from .qos import QoS, qos_for

__all__ = ["MemoryBus", "MemoryNetwork", "NetworkStats"]

log = logging.getLogger("muster.bus")


class _MemSubscription(Subscription):
    def __init__(self, bus: "MemoryBus", keyexpr: str, handler: MessageHandler,
                 latest_only: bool) -> None:
        self.bus, self.keyexpr, self.handler = bus, keyexpr, handler
        self.latest_only = latest_only
        self.latest: dict[str, Packet] = {}
        self.active = True
        self.arrived = 0  # samples that reached this subscription
        self.superseded = 0  # latest_only: samples replaced by a newer one before poll()

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            self.bus._unsubscribe(self)


class _MemWatcher(Subscription):
    def __init__(self, bus: "MemoryBus", handler: LivelinessHandler) -> None:
        self.bus, self.handler = bus, handler
        self.known: set[str] = set()
        self.active = True

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            if self in self.bus._watchers:
                self.bus._watchers.remove(self)


class _MemQueryable(Subscription):
    def __init__(self, bus: "MemoryBus", keyexpr: str, handler: QueryHandler) -> None:
        self.bus, self.keyexpr, self.handler = bus, keyexpr, handler
        self.active = True

    def undeclare(self) -> None:
        if self.active:
            self.active = False
            if self in self.bus._queryables:
                self.bus._queryables.remove(self)


class MemoryBus(Bus):
    """One node's bus on a `MemoryNetwork`; create it with `network.bus(node, mission)`.

    `poll(timeout)` never sleeps: when its inbox is empty it moves the network clock forward to
    the next deliveries, up to now + timeout, until something arrives for this node. `get`
    calls the matching queryables at once (its timeout is not used). Envelopes carry the
    simulated clock as their wall time.
    """

    def __init__(self, network: MemoryNetwork, node: str, mission: str) -> None:
        self.network = network
        self.node = check_id(node, "node id")
        self.keys = KeySpace(mission)
        self.stats = BusStats()
        self._inbound = Inbound(self.keys, self.stats, self.node)
        self._seq = itertools.count(1)
        self._inbox: deque[tuple] = deque()
        self._subs: list[_MemSubscription] = []
        self._watchers: list[_MemWatcher] = []
        self._queryables: list[_MemQueryable] = []
        self._declared: dict[str, QoS] = {}
        self._key_cache = KeyCache(self.keys, self.node)
        self._token = False
        self._alive = True  # False once killed or closed
        self._closed = False

    # -- Bus -----------------------------------------------------------------------------------

    def publish(self, body: Body, *, sim_time: float = 0.0, key: str | None = None) -> Envelope:
        self._check_open()
        env = make_envelope(self.node, next(self._seq), body, sim_time, self.network.now)
        if key is None:
            key = self._key_cache.key(body)
        if key not in self._declared:  # as ZenohBus declares one publisher per key
            self._declared[key] = qos_for(env.type)
        data = encode(env)
        self.stats.published[env.type] += 1
        if self._alive:
            self.network.send(Packet(key, data))
        return env

    def subscribe(self, keyexpr: str, handler: MessageHandler, *,
                  latest_only: bool = False) -> Subscription:
        self._check_open()
        sub = _MemSubscription(self, check_keyexpr(keyexpr), handler, latest_only)
        self._subs.append(sub)
        self.network.subscription_changed(sub, True)
        return sub

    def declare_token(self) -> None:
        self._check_open()
        if not self._token and self._alive:
            self._token = True
            self.network.token_changed(self.keys.mission, self.node, True)

    def watch_liveliness(self, handler: LivelinessHandler) -> Subscription:
        self._check_open()
        watcher = _MemWatcher(self, handler)
        self._watchers.append(watcher)
        # History, as Zenoh's history=True: the tokens alive now are reported at the next poll.
        for node in sorted(self.network.alive_nodes(self.keys.mission)):
            self._inbox.append((LIVE, watcher, node, True))
        return watcher

    def declare_queryable(self, keyexpr: str, handler: QueryHandler) -> Subscription:
        self._check_open()
        queryable = _MemQueryable(self, check_keyexpr(keyexpr), handler)
        self._queryables.append(queryable)
        return queryable

    def get(self, keyexpr: str, *, params: str = "", timeout: float = 1.0) -> list[Envelope]:
        self._check_open()
        check_keyexpr(keyexpr)
        if not self._alive:
            return []
        replies: list[Envelope] = []
        for bus in self.network.buses:
            for queryable in list(bus._queryables):
                if queryable.active and intersects(queryable.keyexpr, keyexpr):
                    for key, data in bus._answer(queryable, keyexpr, params):
                        env = self._inbound.accept(key, data)
                        if env is not None:
                            replies.append(env)
        return replies

    def alive_nodes(self) -> set[str]:
        self._check_open()
        return self.network.alive_nodes(self.keys.mission)

    def router_connected(self) -> bool:
        return True

    def poll(self, timeout: float = 0.0) -> int:
        if not self._alive:
            return 0
        net = self.network
        net.deliver_due()
        if not self._inbox and timeout > 0:
            deadline = net.now + timeout
            while not self._inbox:
                t = net.next_delivery_time()
                if t is None or t > deadline:
                    break
                net.deliver_due(t)
        dispatched = 0
        inbox = self._inbox
        # Only what is there now: items queued by the handlers wait for the next poll.
        for _ in range(len(inbox)):
            if not self._alive:
                break
            dispatched += self._dispatch(inbox.popleft())
        return dispatched

    def close(self) -> None:
        if self._closed:
            return
        self.die()
        self._closed = True

    # -- memory-only ---------------------------------------------------------------------------

    def declared_qos(self, key: str) -> QoS | None:
        """The QoS this bus declared for publishing on `key` (None before the first publish)."""
        return self._declared.get(key)

    @property
    def pending(self) -> int:
        """Items waiting in this bus's inbox for the next `poll()`."""
        return len(self._inbox)

    @property
    def alive(self) -> bool:
        """False once the bus was killed or closed."""
        return self._alive

    # -- what the network calls (protocol.memory_network.Endpoint) -----------------------------

    @property
    def subscriptions(self) -> Sequence[_MemSubscription]:
        return self._subs

    @property
    def watchers(self) -> Sequence[_MemWatcher]:
        return self._watchers

    def die(self) -> None:
        """The node is gone (`MemoryNetwork.kill`, or `close`): its token is lost, nothing
        reaches it any more."""
        if not self._alive:
            return
        self._alive = False
        if self._token:
            self._token = False
            self.network.token_changed(self.keys.mission, self.node, False)
        self._inbox.clear()
        for sub in self._subs:
            self.network.subscription_changed(sub, False)
        for group in (self._subs, self._watchers, self._queryables):
            for item in group:
                item.active = False
            group.clear()
        self.network.detach(self)

    def deliver(self, item: object, subs: tuple[_MemSubscription, ...]) -> int:
        """`item` reaches this bus: a packet for `subs` (routed when it was sent), or a
        liveliness change."""
        if not self._alive:
            return 0
        if type(item) is not Packet:
            self._inbox.append(item)  # liveliness event
            return 1
        self.network.stats.delivered += 1
        for sub in subs:
            if not sub.active:  # undeclared while the sample was in flight
                continue
            sub.arrived += 1
            if sub.latest_only:
                if item.key in sub.latest:
                    sub.superseded += 1
                else:
                    self._inbox.append((LATEST, sub, item.key))
                sub.latest[item.key] = item
            else:
                self._inbox.append((MSG, sub, item))
        return 1

    # -- internals -----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise BusClosed(f"bus of node {self.node!r} is closed")

    def _unsubscribe(self, sub: _MemSubscription) -> None:
        if sub in self._subs:
            self._subs.remove(sub)
        self.network.subscription_changed(sub, False)

    def _dispatch(self, item: tuple) -> int:
        kind = item[0]
        if kind == LIVE:
            _, watcher, node, alive = item
            if not watcher.active or alive == (node in watcher.known):
                return 0
            (watcher.known.add if alive else watcher.known.discard)(node)
            self.arrival = self.network.now
            watcher.handler(node, alive)
            return 1
        sub = item[1]
        packet = item[2] if kind == MSG else sub.latest.pop(item[2])
        if not sub.active:
            return 0
        decoded = packet.decoded
        if decoded is None:
            try:
                decoded = decode(packet.data)
            except ProtocolError as exc:
                decoded = exc
            packet.decoded = decoded
        mission = self.keys.mission
        if packet.accepted == mission:
            # Another receiver of this mission already ran the same (pure) checks on the
            # same key and envelope: only the count is ours to keep.
            env = decoded
            self.stats.received[env.type] += 1
        else:
            env = self._inbound.accept_decoded(packet.key, decoded)
            if env is None:
                return 0
            packet.accepted = mission
        self.arrival = self.network.now
        sub.handler(packet.key, env)
        return 1

    def _answer(self, queryable: _MemQueryable, keyexpr: str,
                params: str) -> list[tuple[str, bytes]]:
        """Run a queryable's handler and encode its replies (this bus is the replier)."""
        try:
            bodies = queryable.handler(keyexpr, params)
        except Exception:  # as on Zenoh: a failing queryable is logged, the query still ends
            log.exception("%s: queryable %s failed", self.node, queryable.keyexpr)
            return []
        out = []
        for body in bodies:
            key = self.keys.for_body(self.node, body)
            if not intersects(key, keyexpr):
                log.warning("%s: reply on %s does not match query %s; dropped (as Zenoh does)",
                            self.node, key, keyexpr)
                continue
            env = make_envelope(self.node, next(self._seq), body, 0.0, self.network.now)
            self.stats.published[env.type] += 1
            out.append((key, encode(env)))
        return out


class MemoryNetwork(Network):
    """The simulated network (`protocol.memory_network.Network`), making its own buses."""

    def bus(self, node: str, mission: str) -> MemoryBus:
        """A new bus for `node` in `mission` (a node killed earlier may come back this way)."""
        bus = MemoryBus(self, node, mission)
        self.attach(bus)
        return bus

"""The simulated network behind `MemoryBus`: clock, seeded delivery faults, routing, tokens.

`Network` plays the router. It owns the random generator (one seed reproduces a run) and the
clock; nothing here reads wall time. It knows its buses only as `Endpoint`s, so that this module
does not import the bus's (`protocol.memory_bus.MemoryNetwork` is this network with the factory
of its buses, `bus()`).

Delivery model, per receiver (each link is independent): lost with probability `loss`; else
scheduled at now + latency (a constant, or uniform in (lo, hi)); with probability `reorder` an
extra uniform delay in [0, reorder_window) lets later messages overtake it; with probability
`duplicate` a second copy is scheduled with its own latency. Equal delivery times keep publish
order. A sample is routed when it is published, as a router does: it reaches the subscriptions
that existed then (and are still declared when it lands). Liveliness changes are never lost and
arrive after the minimum latency, behind whatever the dead node sent before (as over one TCP
link through a router). Queries are answered synchronously, without latency or loss
(`MemoryBus.get`).
"""

from __future__ import annotations

import heapq
import itertools
import random
from collections import Counter
from dataclasses import dataclass
from collections.abc import Sequence
from typing import Any, Protocol

from .errors import ProtocolError
from .keyexpr import FamilyCache, intersects
from .keys import KeySpace
from .messages import Envelope

FAMILY_CHUNK = 3  # muster/v1/<mission>/<family>/...

MSG, LATEST, LIVE = 0, 1, 2  # kinds of the items in a bus's inbox


class Endpoint(Protocol):
    """What the network needs of a bus on it (`protocol.memory_bus.MemoryBus` is one)."""

    node: str
    keys: KeySpace

    @property
    def subscriptions(self) -> Sequence[Any]:
        """Its live subscriptions, in the order they were declared."""

    @property
    def watchers(self) -> Sequence[Any]:
        """Its live liveliness watchers."""

    def deliver(self, item: object, subs: tuple) -> int:
        """`item` (a `Packet` for `subs`, or a liveliness item) arrives; 1 if it was taken."""

    def die(self) -> None:
        """The node is gone (killed): its token, subscriptions and inbox with it."""


class Packet:
    """One published sample: key, bytes, and the decode verdict once a receiver computed it."""

    __slots__ = ("key", "data", "decoded", "accepted")

    def __init__(self, key: str, data: bytes) -> None:
        self.key = key
        self.data = data
        self.decoded: Envelope | ProtocolError | None = None
        self.accepted: str | None = None  # mission whose inbound checks this packet passed


@dataclass
class NetworkStats:
    """What the network did to the traffic (per receiver copy)."""

    sent: int = 0  # publishes that reached the network
    scheduled: int = 0  # receiver copies put in flight (duplicates included)
    delivered: int = 0  # copies handed to a live receiver's inbox
    lost: int = 0
    duplicated: int = 0
    reordered: int = 0


class Network:
    """A simulated network joining buses; see the module docstring for the model."""

    def __init__(self, seed: int = 0, latency: float | tuple[float, float] = 0.0,
                 loss: float = 0.0, duplicate: float = 0.0, reorder: float = 0.0,
                 reorder_window: float = 0.05) -> None:
        lo, hi = latency if isinstance(latency, tuple) else (latency, latency)
        if not 0.0 <= lo <= hi:
            raise ValueError(f"latency must be >= 0 and lo <= hi, got {latency!r}")
        for name, p in (("loss", loss), ("duplicate", duplicate), ("reorder", reorder)):
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {p!r}")
        if reorder_window < 0:
            raise ValueError(f"reorder_window must be >= 0, got {reorder_window!r}")
        self.rng = random.Random(seed)
        self.stats = NetworkStats()
        self._lo, self._hi = float(lo), float(hi)
        self._loss, self._duplicate, self._reorder = loss, duplicate, reorder
        self._reorder_window = reorder_window
        self._now = 0.0
        self._heap: list[tuple[float, int, Endpoint, object, tuple]] = []
        self._counter = itertools.count()
        self._buses: list[Endpoint] = []  # live buses, creation order (keeps runs deterministic)
        self._routes = FamilyCache(FAMILY_CHUNK)  # key -> tuple of receiving buses
        # Subscriptions indexed by the key family chunk they name literally, so routing a new
        # key looks only at the subscriptions that can match it (bids go to one auctioneer,
        # not past every robot). Wildcard families go to `_wild_subs`.
        self._family_subs: dict[str, list] = {}
        self._wild_subs: list = []
        self._order: dict[int, int] = {}  # id(bus) -> creation rank, for deterministic routes
        self._tokens: Counter[tuple[str, str]] = Counter()  # (mission, node) -> live tokens

    # -- clock ---------------------------------------------------------------------------------

    @property
    def now(self) -> float:
        return self._now

    @now.setter
    def now(self, t: float) -> None:
        self.advance_to(t)

    def advance_to(self, t: float) -> None:
        """Move the clock to `t` (never backwards). Deliveries are moved by `deliver_due`."""
        if t < self._now:
            raise ValueError(f"time cannot go back: now={self._now}, asked {t}")
        self._now = t

    def next_delivery_time(self) -> float | None:
        """Time of the earliest pending delivery, or None when nothing is in flight."""
        return self._heap[0][0] if self._heap else None

    def deliver_due(self, t: float | None = None) -> int:
        """Advance to `t` (default: now) and move every delivery due by then into its receiver's
        inbox; handlers run at the receiver's next `poll()`. Returns the number moved."""
        if t is None:
            t = self._now
        elif t > self._now:
            self._now = t
        heap, moved = self._heap, 0
        while heap and heap[0][0] <= t:
            _, _, bus, item, subs = heapq.heappop(heap)
            moved += bus.deliver(item, subs)
        return moved

    def flush(self) -> int:
        """Deliver everything in flight whatever its time (for tests without a clock); the clock
        does not move. Returns the number moved."""
        heap, moved = self._heap, 0
        while heap:
            _, _, bus, item, subs = heapq.heappop(heap)
            moved += bus.deliver(item, subs)
        return moved

    # -- nodes ---------------------------------------------------------------------------------

    def attach(self, bus: Endpoint) -> None:
        """`bus` joins the network (a node killed earlier may come back this way)."""
        self._order[id(bus)] = len(self._order)
        self._buses.append(bus)
        self._routes.clear()

    @property
    def buses(self) -> tuple[Endpoint, ...]:
        """The live buses, in the order they joined."""
        return tuple(self._buses)

    def kill(self, node: str) -> int:
        """Simulate SIGKILL of every live bus of `node`: its token is lost, it publishes into the
        void and receives nothing. Returns the number of buses killed."""
        victims = [b for b in self._buses if b.node == node]
        for bus in victims:
            bus.die()
        return len(victims)

    def alive_nodes(self, mission: str) -> set[str]:
        return {node for (m, node), n in self._tokens.items() if m == mission and n > 0}

    def inject(self, key: str, data: bytes) -> None:
        """Put raw bytes on `key` as an unknown publisher would (tests, fuzzing)."""
        self.stats.sent += 1
        packet = Packet(key, data)
        for bus, subs in self._route(key):
            self._schedule(bus, packet, subs)

    # -- what the buses tell the network -------------------------------------------------------

    def send(self, packet: Packet) -> None:
        """A bus published `packet`."""
        self.stats.sent += 1
        for bus, subs in self._route(packet.key):
            self._schedule(bus, packet, subs)

    def subscription_changed(self, sub: Any, added: bool) -> None:
        """A bus declared (or undeclared) `sub`: only the cached routes of the keys its key
        expression matches can change."""
        chunks = sub.keyexpr.split("/")
        family = chunks[FAMILY_CHUNK] if len(chunks) > FAMILY_CHUNK else "**"
        wild = any("*" in c for c in chunks[:FAMILY_CHUNK + 1]) or len(chunks) <= FAMILY_CHUNK
        group = self._wild_subs if wild else self._family_subs.setdefault(family, [])
        if added:
            group.append(sub)
        elif sub in group:
            group.remove(sub)
        self._routes.drop_matching(sub.keyexpr)

    def token_changed(self, mission: str, node: str, alive: bool) -> None:
        """A bus of `node` declared (alive) or lost its liveliness token."""
        k = (mission, node)
        self._tokens[k] += 1 if alive else -1
        if self._tokens[k] != (1 if alive else 0):
            return  # another bus of that node still holds (or already held) the token
        if not alive:
            del self._tokens[k]
        t = self._now + self._lo
        for bus in self._buses:
            if bus.keys.mission == mission:
                for w in bus.watchers:
                    heapq.heappush(self._heap,
                                   (t, next(self._counter), bus, (LIVE, w, node, alive), ()))

    def detach(self, bus: Endpoint) -> None:
        """`bus` left the network (closed or killed)."""
        if bus in self._buses:
            self._buses.remove(bus)
        self._routes.clear()

    # -- internals -----------------------------------------------------------------------------

    def _route(self, key: str) -> tuple[tuple[Endpoint, tuple], ...]:
        """The receivers of `key`: (bus, its subscriptions matching it), in bus creation then
        subscription order. Computed once per key, as a router does, not once per receiver."""
        route = self._routes.get(key)
        if route is None:
            chunks = key.split("/")
            family = chunks[FAMILY_CHUNK] if len(chunks) > FAMILY_CHUNK else ""
            hit = {sub for group in (self._family_subs.get(family, ()), self._wild_subs)
                   for sub in group if sub.active and intersects(sub.keyexpr, key)}
            buses = sorted({id(sub.bus): sub.bus for sub in hit}.values(),
                           key=lambda b: self._order[id(b)])
            route = tuple((bus, tuple(s for s in bus.subscriptions if s in hit))
                          for bus in buses)
            self._routes.set(key, route)
        return route

    def _latency(self) -> float:
        return self._lo if self._lo == self._hi else self.rng.uniform(self._lo, self._hi)

    def _schedule(self, bus: Endpoint, packet: Packet, subs: tuple) -> None:
        rng, stats = self.rng, self.stats
        if self._loss and rng.random() < self._loss:
            stats.lost += 1
            return
        t = self._now + self._latency()
        if self._reorder and rng.random() < self._reorder:
            t += rng.random() * self._reorder_window
            stats.reordered += 1
        heapq.heappush(self._heap, (t, next(self._counter), bus, packet, subs))
        stats.scheduled += 1
        if self._duplicate and rng.random() < self._duplicate:
            heapq.heappush(self._heap,
                           (self._now + self._latency(), next(self._counter), bus, packet, subs))
            stats.duplicated += 1
            stats.scheduled += 1

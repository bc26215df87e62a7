"""The bus interface every muster process talks through (docs/architecture.md §1, §4).

Two implementations pass one contract suite (tests/protocol/test_bus_contract.py):
`protocol.memory_bus.MemoryBus` (in-process, seeded latency/loss/duplication/reordering, for
`muster sim` and tests) and `protocol.zenoh_bus.ZenohBus` (a Zenoh client session to a router).

Threading contract: transport callbacks only enqueue. Subscription handlers and liveliness
handlers run inside `poll()`, on the caller's thread, so a process has exactly one loop that feeds
its core. Queryable handlers are the exception: they run on the transport's thread (a query must
be answered even while the loop is busy), so they must only read immutable data, e.g. a snapshot
the loop replaces atomically, or take a lock the loop holds while it changes what they read.

Receive rule (docs/protocol.md §14; both buses run `protocol.inbound`): a sample is accepted only
if its bytes decode, its key is a v1 key of this mission, its sender is the key's publisher and it
sits on exactly the key its sender and body determine (`keys.for_body(sender, body) == key`; for
`mission` any sender may answer). Everything else is dropped and counted in `stats.rejected` by
reason (`protocol.inbound.REASONS`), and logged once per (reason, publisher).
A node receives its own publications when it subscribes to their key, as on Zenoh.
`stats.received` counts accepted samples per subscription delivery (and per valid get reply).
Exceptions raised by handlers propagate out of `poll()`: they are our bugs, not the peer's.
"""

from __future__ import annotations

import abc
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Self

from .keys import KeySpace
from .messages import Body, Envelope

MessageHandler = Callable[[str, Envelope], None]  # (key, envelope)
LivelinessHandler = Callable[[str, bool], None]  # (node id, alive?)
QueryHandler = Callable[[str, str], list[Body]]  # (key expression asked, parameters) -> bodies


@dataclass
class BusStats:
    """Counters a process reports: what it sent, received, and rejected (and why)."""

    published: Counter[str] = field(default_factory=Counter)  # by message type
    received: Counter[str] = field(default_factory=Counter)  # by message type
    rejected: Counter[str] = field(default_factory=Counter)  # by reason
    foreign_versions: set[str] = field(default_factory=set)  # senders seen with another major


class BusError(Exception):
    """The bus cannot do what was asked (e.g. no router reachable at the endpoint)."""


class BusClosed(BusError):
    """`publish`, `subscribe`, `get`... on a bus that was closed."""


class Subscription(abc.ABC):
    """A declared subscription, liveliness watch or queryable; `undeclare()` is idempotent.

    Message subscriptions count `arrived` (samples that reached it, before validation) and
    `superseded` (latest_only: samples replaced by a newer one on the same key before `poll()`).
    """

    arrived: int = 0
    superseded: int = 0

    @abc.abstractmethod
    def undeclare(self) -> None: ...


class Bus(abc.ABC):
    """A node's connection to one mission's key space."""

    node: str
    keys: KeySpace
    stats: BusStats
    # Wall time (time.time(); the network's clock in memory) at which the item whose handler is
    # running reached this node: what a death's detection time is measured by, rather than
    # when a busy loop came round to it.
    arrival: float = 0.0

    @abc.abstractmethod
    def publish(self, body: Body, *, sim_time: float = 0.0, key: str | None = None) -> Envelope:
        """Wrap `body` in an envelope (sender = this node, next sequence number) and send it.

        The key defaults to `keys.for_body(node, body)`. Protocol messages go reliable with
        BLOCK congestion control; `WorldState` telemetry with DROP.
        """

    @abc.abstractmethod
    def subscribe(self, keyexpr: str, handler: MessageHandler, *,
                  latest_only: bool = False) -> Subscription:
        """Deliver every valid message on `keyexpr` to `handler` during `poll()`.

        Messages that fail to decode, or whose envelope sender is not the publisher named by the
        key, are dropped and counted in `stats.rejected`. With `latest_only`, only the newest
        undelivered message per key is kept (ring buffer for telemetry).
        """

    @abc.abstractmethod
    def declare_token(self) -> None:
        """Declare this node's liveliness token `alive/<node>`; its loss is this node's death."""

    @abc.abstractmethod
    def watch_liveliness(self, handler: LivelinessHandler) -> Subscription:
        """Report (node, True) for every token alive now and later, (node, False) on each loss.

        Only transitions are reported: a node already reported alive is not reported again."""

    @abc.abstractmethod
    def declare_queryable(self, keyexpr: str, handler: QueryHandler) -> Subscription:
        """Answer `get`s on `keyexpr`; see the module docstring for the threading rule."""

    @abc.abstractmethod
    def get(self, keyexpr: str, *, params: str = "", timeout: float = 1.0) -> list[Envelope]:
        """Query the queryables matching `keyexpr`; returns the valid replies (maybe none).

        A queryable's reply bodies are sent on `keys.for_body(replier, body)` and validated like
        published messages; a reply whose key does not match `keyexpr` is dropped by the replier.
        """

    @abc.abstractmethod
    def alive_nodes(self) -> set[str]:
        """The nodes whose liveliness token is alive now, asked of the network (not the watcher's
        view). Watchers whose view disagrees are sent the missing (node, alive) events."""

    @abc.abstractmethod
    def router_connected(self) -> bool:
        """False when this node has lost its router: every token then looks lost at once, so a
        process can tell 'router gone' from 'everybody died'. Always True in memory."""

    @abc.abstractmethod
    def poll(self, timeout: float = 0.0) -> int:
        """Run the handlers of everything received; wait up to `timeout` s for the first item.

        Returns the number of items dispatched.
        """

    @abc.abstractmethod
    def close(self) -> None:
        """Undeclare everything (token loss is seen by the others) and close; idempotent.

        After close, `poll` returns 0 and `publish`/`subscribe`/`get` raise BusClosed."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

"""The bus interface every muster process talks through (DESIGN.md §1, §4).

Two implementations pass one contract suite (tests/protocol/test_bus_contract.py):
`protocol.memory_bus.MemoryBus` (in-process, seeded latency/loss/duplication/reordering, for
`muster sim` and tests) and `protocol.zenoh_bus.ZenohBus` (a Zenoh client session to a router).

Threading contract: transport callbacks only enqueue. Subscription handlers and liveliness
handlers run inside `poll()`, on the caller's thread, so a process has exactly one loop that feeds
its core. Queryable handlers are the exception: they run on the transport's thread (a query must
be answered even while the loop is busy), so they must only read immutable data, e.g. a snapshot
the loop replaces atomically.
"""

from __future__ import annotations

import abc
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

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


class Subscription(abc.ABC):
    @abc.abstractmethod
    def undeclare(self) -> None: ...


class Bus(abc.ABC):
    """A node's connection to one mission's key space."""

    node: str
    keys: KeySpace
    stats: BusStats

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
        """Report (node, True) for every token alive now and later, (node, False) on each loss."""

    @abc.abstractmethod
    def declare_queryable(self, keyexpr: str, handler: QueryHandler) -> Subscription:
        """Answer `get`s on `keyexpr`; see the module docstring for the threading rule."""

    @abc.abstractmethod
    def get(self, keyexpr: str, *, params: str = "", timeout: float = 1.0) -> list[Envelope]:
        """Query the queryables matching `keyexpr`; returns the valid replies (maybe none)."""

    @abc.abstractmethod
    def poll(self, timeout: float = 0.0) -> int:
        """Run the handlers of everything received; wait up to `timeout` s for the first item.

        Returns the number of items dispatched.
        """

    @abc.abstractmethod
    def close(self) -> None:
        """Undeclare everything and close; idempotent."""

    def __enter__(self) -> "Bus":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

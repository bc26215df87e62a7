"""What goes into the decision core and what comes out of it (sans-IO, docs/architecture.md §2).

The core never reads a clock: every event carries `now` (sim seconds). Its outputs are protocol
bodies to publish (peer messages and body commands alike) and wake-up requests.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.messages import Body, ObjectState, Snapshot, TaskEvent


@dataclass(frozen=True)
class Start:
    """The core starts (or restarts) at `now`; `snapshots` are peers' and the world's replies to
    `get snapshot/*`, empty on a fresh start."""

    now: float
    snapshots: tuple[Snapshot, ...] = ()


@dataclass(frozen=True)
class BodyUpdate:
    """The robot's own body as the world reports it."""

    now: float
    x: float
    y: float
    battery: float
    moving: bool = False  # False once the last goto/inspect target is reached
    carrying: str = ""
    stopped: bool = False  # stopped by a fault or an empty battery
    # the task the world has the body on ("" none); None where the world does not say (the
    # simulator's world adopts every command)
    task: str | None = None


@dataclass(frozen=True)
class WorldTask:
    """A `task/<id>` event from the world; `at` is the world's own time stamp of it (the
    envelope's sim time), which every robot shares whatever the delivery delay."""

    now: float
    event: TaskEvent
    at: float = -1.0


@dataclass(frozen=True)
class WorldObjects:
    """Where boxes and items are now (from the world's state; sent when they moved)."""

    now: float
    objects: tuple[ObjectState, ...]


@dataclass(frozen=True)
class PeerMessage:
    """A protocol message from another node (already validated and sender-checked by the bus)."""

    now: float
    sender: str
    body: Body


@dataclass(frozen=True)
class PeerJoined:
    now: float
    node: str


@dataclass(frozen=True)
class PeerLost:
    now: float
    node: str


@dataclass(frozen=True)
class Tick:
    """Timer: a wake-up the core asked for, or the runtime's periodic tick."""

    now: float


@dataclass(frozen=True)
class Resync:
    """The runtime's link came back after a cut (messages may have been missed meanwhile):
    peers' and the world's snapshots, merged into the beliefs as at a restart."""

    now: float
    snapshots: tuple[Snapshot, ...] = ()


Event = (Start | BodyUpdate | WorldTask | WorldObjects | PeerMessage | PeerJoined | PeerLost
         | Tick | Resync)


@dataclass(frozen=True)
class Publish:
    """Publish a body (the runtime wraps it in an envelope and picks the key)."""

    body: Body


@dataclass(frozen=True)
class WakeUp:
    """Ask for a Tick at sim time `at` (at the latest; extra ticks are harmless)."""

    at: float


@dataclass(frozen=True)
class Listen:
    """Start (on=True) or stop listening to one task's `bid/<task>/*` or `join/<task>/*` keys.

    Only an auctioneer needs a task's bids, and only the robots that bid (the possible members)
    need its joins, so those are not broadcast to every robot. The runtime must subscribe
    before it carries out the actions that follow."""

    task: str
    on: bool
    family: str = "bid"  # "bid" | "join"


Action = Publish | WakeUp | Listen

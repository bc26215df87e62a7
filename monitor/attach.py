"""Wiring a reducer (monitor.state.MissionState) to a bus: the monitor process, `muster watch`,
`muster status` and the launcher's display all listen the same way.

Everything is subscribed per key family, so world/state can be latest-only (a slow reader
skips telemetry instead of queueing it) while every protocol message is delivered.
"""

from __future__ import annotations

from collections.abc import Callable

from protocol.bus import Bus, Subscription
from protocol.messages import MissionDoc, Snapshot

from .state import MissionState

# Every family of the key space but alive/ (liveliness) and world/ (latest-only, below).
FAMILIES = ("status", "intent", "auction", "bid", "award", "join", "leave", "task", "cmd",
            "fault", "mission", "snapshot")

Clock = Callable[[], float]


def attach(bus: Bus, state: MissionState, clock: Clock) -> list[Subscription]:
    """Feed `state` with everything `bus` hears (handlers run in `bus.poll()`); returns the
    subscriptions (keep them: undeclare to stop)."""
    def on_message(key: str, env) -> None:
        if env.sender != bus.node:
            state.on_message(env, clock())

    subs = [bus.subscribe(bus.keys.family_all(f), on_message) for f in FAMILIES]
    subs.append(bus.subscribe(bus.keys.world_state(), on_message, latest_only=True))
    subs.append(bus.watch_liveliness(lambda node, alive: state.on_liveliness(node, alive,
                                                                             clock())))
    return subs


def fetch_snapshots(bus: Bus, timeout: float = 1.0) -> list[Snapshot]:
    """Every `snapshot/*` answer but this node's own."""
    return [env.body for env in bus.get(bus.keys.snapshot_all(), timeout=timeout)
            if isinstance(env.body, Snapshot) and env.sender != bus.node]


def fetch_mission(bus: Bus, timeout: float = 1.0) -> MissionDoc | None:
    """The mission definition some node serves on `mission` (monitor, launcher, agents)."""
    for env in bus.get(bus.keys.mission_key(), timeout=timeout):
        if isinstance(env.body, MissionDoc) and env.body.mission == bus.keys.mission:
            return env.body
    return None

"""The agent process: one decision core wired to the bus, the world's clock and the body.

This is the only module of agent/ that touches the transport and the wall clock; the core
(agent.core) stays sans-IO and runs unchanged in `muster sim` (muster/sim/engine.py is the
reference this mirrors). One loop owns everything: bus callbacks only enqueue, `bus.poll()` runs
the handlers on this thread, and every handler turns what arrived into one core event whose
actions are carried out at once:

- `world/body/<me>` (latest only): advances the world clock (agent.clock); this robot's body
  becomes a `BodyUpdate` when worth one (agent.bodyfeed); `world/objects`: the boxes and items
  that moved, as a `WorldObjects` (the world's snapshot has them all at the start);
- status, intent, auction, award, join, leave (from other robots): `PeerMessage`;
  `task/<id>` from the world: `WorldTask` stamped with the world's own time;
- bids only for the tasks the core auctions (`Listen` actions);
- liveliness of other robots: `PeerJoined` / `PeerLost`;
- wake-ups the core asked for, and a periodic tick: `Tick`.

Everything one `poll()` dispatched is fed to the core as one batch (`handle_many`): the core
applies each event and decides once, as `muster sim` feeds the events of one instant.

Start-up order: subscribe everything and watch liveliness, then declare the liveliness token
(from then on nothing sent to this robot is lost: what arrives before its core runs is held and
fed right after the start); wait for the first world time; ask every peer and the world for
their snapshots (a restarted robot rebuilds its beliefs from them); start the core with the
peers already known, as `muster sim` does; only then answer `snapshot/<robot>` queries, so no
one ever reads the beliefs of a core that has not started. A launcher that starts the world
after every robot's token is up thus starts every core at about sim time 0 knowing its team.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

from protocol.bus import Bus, Subscription
from protocol.keys import WORLD_NODE
from protocol.linkcut import LinkCutHolder
from protocol.messages import (BodyState, Command, Envelope, ObjectState, ObjectsMoved, Snapshot,
                               TaskEvent)

from .bodyfeed import BodyFeed
from .clock import WorldClock
from .core import DecisionCore
from .events import (Action, Event, Listen, PeerJoined, PeerLost, PeerMessage, Publish, Resync,
                     Start, Tick, WakeUp, WorldObjects, WorldTask)
from .journal import JournalWriter

log = logging.getLogger("muster.agent")

class NoWorld(Exception):
    """No world time arrived in time: the world is not running for this mission (or elsewhere)."""


@dataclass(frozen=True)
class RuntimeConfig:
    world_timeout: float = 60.0  # wall s to wait for the first world/state
    snapshot_timeout: float = 1.0  # wall s for the replies to `get snapshot/*`
    # sim s between periodic ticks: only a safety net, since the core asks for a wake-up at
    # every time it cares about (`muster sim` runs it on those alone); at 0.2 s every idle
    # agent decided 25 times a wall second at x5, and at 1.0 s the ticks were still one core
    # event in ten at 30 robots
    tick_period: float = 5.0
    max_poll: float = 0.05  # wall s: the loop looks at the clock at least this often
    reconcile_every: float = 5.0  # wall s between liveliness reconciliations
    # When our own link to the router breaks, every token vanishes at once, the world's among
    # them, and that is no reason to free everybody's tasks: losses that come with the world's
    # (in one loop turn) or while it is gone are held until it returns, however long that
    # takes (protocol.linkcut): counting them after a bound freed the tasks of a team that was
    # working them (50 robots: a 12 s cut, and a second coalition pushed a box another was
    # pushing), while nothing can be executed without the world anyway.
    # wall s after the world's return for the peers' tokens to follow (they come back one by
    # one: at 50 robots some took over 1 s, were counted lost and their tasks taken, and in a
    # loaded test suite a router restart once took one more than 3 s)
    rejoin_settle: float = 5.0
    answered_settle: float = 10.0  # ... and for a peer that answered our `get snapshot/*`
    # A robot that saw the world's clock by this sim time was there when the mission began
    # (subscribed before the world started: it holds everything said since). It makes its
    # first decision at exactly this sim time, as every other such robot does, on the
    # mission's own start state with the peers known (as every core of `muster sim` does at
    # t = 0), and hears what its peers already did after that. Deciding each at its own start
    # time (0.1-1.2 s, 30 robots) on what it had heard by then, the agents of one mission made
    # different first plans: two leaders for one task, 51 of 80 auctions without an award,
    # single tasks taken 20 s late. (Plans made at other instants differ too.)
    fresh_start: float = 1.5
    fresh_slack: float = 0.5  # sim s: later than fresh_start + this, it starts as a late joiner


class AgentRuntime:
    """Runs `core` over `bus` until `stop()`.

    Args:
        core: a fresh decision core for this robot (`core.me` is the bus's node).
        bus: the robot's bus (a ZenohBus in the process; any Bus works).
        config: timeouts and periods.
        wall: the wall clock (monotonic seconds), injected for tests.
        journal: where to record every batch fed to the core (agent.journal), if anywhere.
    """

    def __init__(self, core: DecisionCore, bus: Bus, config: RuntimeConfig | None = None,
                 wall: Callable[[], float] = time.monotonic,
                 journal: JournalWriter | None = None) -> None:
        self.core, self.bus = core, bus
        self.journal = journal
        self.me = core.me
        self.cfg = config or RuntimeConfig()
        self.wall = wall
        self.clock = WorldClock()
        self.feed = BodyFeed(self.me)
        self.fed: Counter[str] = Counter()  # core events by type
        self.started = False
        self._robots = frozenset(core.mission.robot_by_id)
        self._stop = False
        # Events that arrived before the start: (liveliness?, event for a given now).
        self._held: list[tuple[bool, Callable[[float], Event]]] = []
        self._batch: list[Event] = []  # events of the current loop turn
        # Moved objects not yet fed: they go to the core in front of the next batch with
        # something else in it (see _flush).
        self._moved: dict[str, ObjectState] = {}
        self._listening: dict[tuple[str, str], Subscription] = {}  # (family, task)
        self._subs: list[Subscription] = []
        self._wake_at = math.inf
        self._next_tick = 0.0
        self._first_world: float | None = None  # the first world time we saw
        # Held while the core changes (handle_many): a `get snapshot/<me>` is answered on the
        # queryable's thread with a snapshot built from the core at that moment, between two
        # batches. (Rebuilt at every belief change instead, in case someone asked, snapshots
        # were 10 % of an agent's CPU at 30 robots: ~180 per agent per run, for a handful of
        # queries.) The loop never holds it while it waits (`bus.get` included), so peers
        # that read each other's snapshots at once (after a router restart) never wait on
        # each other.
        self._core_lock = threading.RLock()
        self.snapshots_built = 0  # answers to `get snapshot/<me>`
        self._reconciled = 0.0
        # No grace: a peer's loss reaches the core at once, in arrival order; those of the
        # turn in which the world's token vanished are given back to the holder.
        self.cuts = LinkCutHolder(rejoin_settle=self.cfg.rejoin_settle,
                                  answered_settle=self.cfg.answered_settle)
        self._cut_this_turn = False

    # ------------------------------------------------------------------ start-up

    def setup(self) -> None:
        """Subscribe to the world, the peers' families and liveliness, then declare the token:
        whoever sees it can reach this robot (what arrives before the start is held)."""
        keys = self.bus.keys
        self._subs.append(self.bus.subscribe(keys.world_body(self.me), self._on_body,
                                             latest_only=True))
        self._subs.append(self.bus.subscribe(keys.world_objects(), self._on_objects))
        for keyexpr in keys.robot_keyexprs(self.core.message_strategy):
            self._subs.append(self.bus.subscribe(keyexpr, self._on_message))
        self._subs.append(self.bus.watch_liveliness(self._on_liveliness))
        self.bus.declare_token()

    def wait_world(self) -> bool:
        """Poll until the first world time arrives; False if stopped meanwhile.

        Raises NoWorld after `config.world_timeout` wall seconds without one."""
        deadline = self.wall() + self.cfg.world_timeout
        while not self.clock.known:
            if self._stop:
                return False
            left = deadline - self.wall()
            if left <= 0:
                raise NoWorld(f"robot {self.me}: no world/body from the world of mission "
                              f"{self.bus.keys.mission!r} within {self.cfg.world_timeout:g} s; "
                              "is `muster world` running for this mission on the same router?")
            self.bus.poll(timeout=min(left, 0.1))
        return True

    def start(self) -> None:
        """Rebuild beliefs from snapshots (or, at a mission's beginning, decide on its start
        state: see `RuntimeConfig.fresh_start`), start the core, feed what was held, answer
        snapshot queries."""
        cfg = self.cfg
        fresh = self._first_world is not None and self._first_world <= cfg.fresh_start
        while fresh and self.now() < cfg.fresh_start and not self._stop:
            self.bus.poll(timeout=cfg.max_poll)
        fresh = fresh and self.now() <= cfg.fresh_start + cfg.fresh_slack
        snaps = () if fresh else self._read_snapshots()
        if fresh:
            log.info("%s: decides at the mission's start (sim %g)", self.me, cfg.fresh_start)
        else:
            log.info("%s: %d snapshot(s) from %s", self.me, len(snaps),
                     ", ".join(sorted(s.node for s in snaps)) or "nobody")
        held, self._held = self._held, []
        now = self.now()
        # The body starts from rest: whatever a previous incarnation of this robot commanded
        # (it was killed mid-task) is cancelled before the core decides anew.
        self.bus.publish(Command(robot=self.me, kind="stop"), sim_time=now)
        # Peers' liveliness first, as in the simulator: the first decision sees who is there.
        t0 = cfg.fresh_start if fresh else now
        self._batch = [make(t0) for live, make in held if live]
        self._batch.append(Start(t0, snaps))
        self.started = True
        if fresh:
            self._flush()  # (what the peers did comes after: they decided on the same)
        objects = tuple(o for s in snaps if s.role == "world" for o in s.objects)
        if objects:  # where the boxes and items are now (moved ones arrive as world/objects)
            self._batch.append(WorldObjects(now, objects))
        self._batch += [make(now) for live, make in held if not live]
        self._flush()
        self._next_tick = now + self.cfg.tick_period
        self._subs.append(self.bus.declare_queryable(self.bus.keys.snapshot(self.me),
                                                     self._answer_snapshot))
        self._reconciled = self.wall()

    # ------------------------------------------------------------------ loop

    def run(self) -> None:
        """The loop, until `stop()`."""
        while not self._stop:
            self.step()

    def step(self) -> None:
        """One turn: poll the bus until the next wake-up (bounded), tick when due, feed the
        turn's events to the core as one batch."""
        cfg = self.cfg
        due = min(self._wake_at, self._next_tick)
        wait = min(self.clock.wall_until(due, self.wall()), cfg.max_poll)
        self.bus.poll(timeout=wait)
        now = self.now()
        if now >= due - 1e-9:
            if now >= self._wake_at - 1e-9:
                self._wake_at = math.inf
            self._next_tick = now + cfg.tick_period
            self._batch.append(Tick(now))
        if self._cut_this_turn:
            self._hold_losses_of_this_turn()
        self._release_losses()
        self._flush()
        wall = self.wall()
        if wall - self._reconciled >= cfg.reconcile_every:
            self._reconciled = wall
            self.bus.alive_nodes()  # a missed liveliness change comes through poll()

    def stop(self) -> None:
        """Ask the loop to return (safe from a signal handler)."""
        self._stop = True

    def now(self) -> float:
        """Current sim time as estimated from the world's telemetry."""
        return self.clock.now(self.wall())

    # ------------------------------------------------------------------ handlers (in poll)

    def _on_body(self, key: str, env: Envelope) -> None:
        bs = env.body
        if not isinstance(bs, BodyState):
            return
        self.clock.observe(bs.time, bs.speed, self.wall())
        if self._first_world is None:
            self._first_world = bs.time
        if not self.started:
            return
        up = self.feed.update(bs.robot, self.now())
        if up is not None:
            self._batch.append(up)

    def _on_objects(self, key: str, env: Envelope) -> None:
        # Before the start the world's snapshot, read later, tells where everything is.
        if self.started and isinstance(env.body, ObjectsMoved):
            for o in env.body.objects:
                self._moved[o.id] = o

    def _on_message(self, key: str, env: Envelope) -> None:
        if env.sender == self.me:
            return  # our own publications come back on the families we hear
        body = env.body
        if isinstance(body, TaskEvent):
            at = env.sim_time
            self._deliver(lambda now: WorldTask(now, body, at))
        else:
            sender = env.sender
            self._deliver(lambda now: PeerMessage(now, sender, body))

    def _on_liveliness(self, node: str, alive: bool) -> None:
        if node == self.me or node not in self._robots:
            if node != self.me:
                log.info("%s: node %s %s", self.me, node, "alive" if alive else "lost")
            if node == WORLD_NODE and self.started:
                self._world_liveliness(alive)
            return
        log.info("%s: robot %s %s", self.me, node, "joined" if alive else "lost")
        if not self.started:
            kind = PeerJoined if alive else PeerLost
            self._deliver(lambda now: kind(now, node), liveliness=True)
        elif not alive:
            if not self.cuts.lost(node, self.wall()):
                # in arrival order: what peers did about the death comes after it
                self._deliver(lambda now: PeerLost(now, node), liveliness=True)
        elif not self.cuts.returned(node):  # (a held loss and its return cancel out)
            was_lost = node not in self.core.b.alive
            self._deliver(lambda now: PeerJoined(now, node), liveliness=True)
            if was_lost:
                self._read_peer(node)

    def _world_liveliness(self, alive: bool) -> None:
        if not alive:
            self.cuts.world_lost(self.wall())
            self._cut_this_turn = True
            log.warning("%s: the world's token vanished: holding peers' losses until it is "
                        "back (our own link, most likely)", self.me)
        elif self.cuts.world_back(self.wall()):
            self._resync()

    def _release_losses(self) -> None:
        """Hand the core the held losses once the world is back and the others' tokens had a
        moment to follow."""
        if not self.cuts.settling:
            return
        for node, _ in self.cuts.settle(self.wall()):
            self._deliver(lambda now, node=node: PeerLost(now, node), liveliness=True)

    def _hold_losses_of_this_turn(self) -> None:
        """The world's token vanished in this turn: the robots' losses that came with it are
        most likely our own link's, so they wait for the world too."""
        self._cut_this_turn = False
        kept: list[Event] = []
        for ev in self._batch:
            if isinstance(ev, PeerLost):
                self.cuts.hold(ev.node)
            else:
                kept.append(ev)
        self._batch = kept

    def _read_snapshots(self, key: str | None = None) -> tuple[Snapshot, ...]:
        """The replies to `get snapshot/*` (or to `key`, one node's), not our own."""
        replies = self.bus.get(key or self.bus.keys.snapshot_all(),
                               timeout=self.cfg.snapshot_timeout)
        return tuple(env.body for env in replies
                     if isinstance(env.body, Snapshot) and env.sender != self.me)

    def _read_peer(self, node: str) -> None:
        """A robot we counted lost is back (its link was cut, not its life): it may still
        work the task we freed when it vanished, so its own snapshot goes to the core, which
        settles two coalitions of one task by the crossing rule."""
        snaps = self._read_snapshots(self.bus.keys.snapshot(node))
        if snaps:
            self._deliver(lambda now: Resync(now, snaps))

    def _resync(self) -> None:
        """Back from a cut: whatever was published meanwhile is lost to us, so read the
        peers' and the world's snapshots again, as at a restart."""
        snaps = self._read_snapshots()
        # A peer that answered is alive, whether or not its token is back yet (at 50 robots
        # tokens took seconds to follow the world's, and the ones counted lost had their
        # tasks taken by others while they still worked them): its token gets longer.
        self.cuts.answered(snap.node for snap in snaps)
        log.warning("%s: link back; %d snapshot(s) merged; peers not back yet: %s", self.me,
                    len(snaps), ", ".join(self.cuts.holding) or "none")
        self._deliver(lambda now: Resync(now, snaps))

    # ------------------------------------------------------------------ core I/O

    def _deliver(self, make: Callable[[float], Event], liveliness: bool = False) -> None:
        if self.started:
            self._batch.append(make(self.now()))
        else:
            self._held.append((liveliness, make))

    def _flush(self) -> None:
        """Feed what the last poll brought as one batch; carry out the actions."""
        if not self._batch:
            return
        batch, self._batch = self._batch, []
        if self._moved:
            # Objects matter to the core only where a controller chooses a drop point, in a
            # decision some other event brings: fed alone (every world second, to every
            # agent) they were a fifth of the decisions an agent made at 30 robots.
            batch.insert(0, WorldObjects(batch[0].now, tuple(self._moved.values())))
            self._moved = {}
        for ev in batch:
            self.fed[type(ev).__name__] += 1
        if self.journal is not None:
            self.journal.write(self.wall(), batch)
        with self._core_lock:
            actions = self.core.handle_many(batch)
        self._act(actions, self.now())

    def _act(self, actions: list[Action], now: float) -> None:
        for a in actions:
            if isinstance(a, Publish):
                self.bus.publish(a.body, sim_time=now)
            elif isinstance(a, WakeUp):
                self._wake_at = min(self._wake_at, a.at)
            elif isinstance(a, Listen):
                self._listen(a)

    def _listen(self, a: Listen) -> None:
        # Subscribed before the actions that follow are carried out (the auction is published
        # after it): no bid can slip past.
        k = (a.family, a.task)
        if a.on and k not in self._listening:
            keys = self.bus.keys
            keyexpr = keys.bids(a.task) if a.family == "bid" else keys.joins(a.task)
            self._listening[k] = self.bus.subscribe(keyexpr, self._on_message)
        elif not a.on and k in self._listening:
            self._listening.pop(k).undeclare()

    def _answer_snapshot(self, _key: str, _params: str) -> list[Snapshot]:
        """`get snapshot/<me>`: this robot's beliefs now (runs on the queryable's thread)."""
        with self._core_lock:
            self.snapshots_built += 1
            return [self.core.snapshot()]

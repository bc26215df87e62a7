"""The decision core of one robot: events in, actions out (sans-IO, docs/core.md,
docs/architecture.md §2, §5).

It owns the protocol mechanics around a pluggable strategy (agent.strategies), in parts that
each keep their own state: the bidder answers calls for bids (agent.bidder), the auctioneer
runs this robot's own auctions (agent.auctioneer), the keeper holds what it believes of every
coalition and leads its own (agent.keeper), the crew drives its body through the execution
controllers of its coalitions (agent.crew), the watchdog's verdicts are acted on by
agent.giving_up, the status heartbeat is agent.heartbeat, and snapshots are agent.snapshots.
This class routes each event to them and decides once per batch. It never reads a clock,
never sleeps and never touches a socket; the same events in the same order give the same
actions.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterable

from missions.model import Mission
from missions.optional import closed_tasks
from protocol import extension
from protocol.errors import ProtocolError
from protocol.messages import (Auction, Award, Bid, Body, Command, Extension, Intent, Join, Leave,
                               NoBid, Role, Snapshot, Status, TaskEvent)

from . import snapshots, strategies
from .auctioneer import Auctioneer
from .beliefs import Beliefs, TaskState
from .bidder import Bidder
from .classify import Classifier
from .coalition import Coalition
from .crew import Crew
from .events import (Action, BodyUpdate, Event, Listen, PeerJoined, PeerLost, PeerMessage,
                     Publish, Resync, Start, Tick, WakeUp, WorldObjects, WorldTask)
from .execution import Body as BodyState
from .giving_up import GiveUp
from .heartbeat import Heartbeat
from .keeper import Keeper
from .parking import park_spot
from .strategy import CoreConfig, Strategy, View
from .watchdog import is_obstruction


class DecisionCore:
    def __init__(self, mission: Mission, robot: str, strategy: str = "dptss",
                 config: CoreConfig | None = None, *, options: object = None, seed: int = 0):
        """`strategy` by its registered name (agent.strategies), with `options` of its options
        type (None: the defaults); `seed` seeds the strategy's random source with the id."""
        spec = strategies.get(strategy)
        self.mission = mission
        self.me = robot
        self.config = config or CoreConfig()
        self.b = Beliefs(mission, robot)
        self.cls = Classifier(self.b)
        self._has_optional = any(t.optional for t in mission.tasks)
        rt = mission.robot_type(robot)
        pose = mission.robot_by_id[robot].pose
        self.body = BodyState(pose[0], pose[1], rt.battery.capacity)
        self.view = View(mission, robot, self.b, self.cls, self.body, self.config,
                         rng=random.Random(f"{seed}:{robot}"), strategy=spec.name)
        self.strategy: Strategy = spec.make(self.view, spec.defaults() if options is None
                                            else options)
        self.bidder = Bidder(self)
        self.auctioneer = Auctioneer(self)
        self.keeper = Keeper(self)
        self.crew = Crew(self)
        self.giveup = GiveUp(self)
        self.heartbeat = Heartbeat(self)
        self.waiting: tuple[str, float] | None = None  # (task, take the lead at)
        self._radius = rt.radius
        self._parked: tuple[float, float] | None = None  # the last parking spot it went to
        self._listening: set[tuple[str, str]] = set()  # (family, task) subscriptions asked for
        self.started = False
        self.now = 0.0
        self._wake_at = math.inf
        self._out: list[Action] = []
        self._local = 0  # bumped when this robot's own protocol state changes
        self._mine_key: tuple | None = None
        self._mine: list[Coalition] = []
        self.decisions = 0
        self.rejected_extensions = 0  # peers' `ext` bodies that did not unpack

    # ================================================================== entry point
    def handle(self, ev: Event) -> list[Action]:
        """Feed one event; returns the actions to carry out, in order."""
        return self.handle_many((ev,))

    def handle_many(self, events: "Iterable[Event]") -> list[Action]:
        """Feed events that arrived together (same loop turn): each is applied in order, then
        the robot decides once. Equivalent to feeding them one by one, minus the intermediate
        decisions nobody could have acted on."""
        self._out = []
        need = False
        for ev in events:
            need = self._ingest(ev) or need
        if self.started and need:
            self._decide()
        if self.view.outbox:  # the strategy's own messages, after what it decided on
            self._out.extend(Publish(body) for body in self.view.outbox)
            self.view.outbox.clear()
        return self._out

    def _ingest(self, ev: Event) -> bool:
        """Apply one event; True when it may change what this robot decides."""
        self.now = ev.now
        before = (self.b.version, self._local)
        match ev:
            case Start():
                self.started = True
                for snap in ev.snapshots:
                    snapshots.merge(self, snap)
            case BodyUpdate():
                self._on_body(ev)
            case WorldTask():
                self._on_world(ev.event, ev.at if ev.at >= 0 else ev.now)
            case WorldObjects():
                for o in ev.objects:
                    if o.id in self.b.objects:
                        self.b.objects[o.id] = (o.x, o.y)
            case PeerMessage():
                if ev.sender != self.me:
                    self._on_message(ev.sender, ev.body)
            case PeerJoined():
                self.b.peer_joined(ev.node)  # (the classifier notices the new alive set)
            case PeerLost():
                self._on_peer_lost(ev.node)
            case Resync():
                for snap in ev.snapshots:
                    snapshots.merge(self, snap)
                self.crew.resume()
            case Tick():
                pass
        if self._has_optional:
            self._close_optional()
        if isinstance(ev, (PeerMessage, WorldTask)):
            if before == (self.b.version, self._local):
                return False  # bids for others' rounds, statuses...: nothing we decide on
            if before[1] == self._local and self._committed_elsewhere(ev):
                return False  # others' tasks changed, but we are busy with ours
            if before[1] == self._local and self._others_forming(ev):
                return False
        return True

    def _close_optional(self) -> None:
        """Skip for good the optional tasks that can no longer happen (missions.optional):
        no strategy starts one whose window has passed or whose served task has begun."""
        b = self.b
        achieved = {t for t, s in b.tasks.items() if s.achieved}
        started = {t for t, s in b.tasks.items() if s.started_at >= 0}
        new = closed_tasks(b.mission, self.now, achieved, started, b.closed) - b.closed
        if new:
            b.closed |= new
            b.version += 1
            for t in new:
                self.cls.touch(t)
            self.keeper.withdraw_closed(new)

    def _others_forming(self, ev: PeerMessage | WorldTask) -> bool:
        """A free robot hearing other robots form a coalition it is not part of: the team
        follows one assignment, so this changes nothing for it (if views diverged, the next
        world event, timer or the stall fallback makes it look again)."""
        if not isinstance(ev, PeerMessage) or not isinstance(ev.body, (Award, Join, Intent)):
            return False
        if not self.free():
            return False
        body = ev.body
        if self.waiting is not None and self.waiting[0] == body.task:
            return False
        return not (isinstance(body, Award) and any(m.robot == self.me for m in body.members))

    def _committed_elsewhere(self, ev: PeerMessage | WorldTask) -> bool:
        """Busy with a coalition (no round, bid or wait of our own) and `ev` is about another
        task: nothing in it can change what we do before our task ends."""
        if self.auctioneer.round is not None or self.bidder.pending is not None \
                or self.waiting is not None:
            return False
        mine = self.my_coalitions()
        if not mine:
            return False
        task = ev.event.task if isinstance(ev, WorldTask) else getattr(ev.body, "task", None)
        return task is not None and all(c.task != task for c in mine)

    # ================================================================== services of the parts
    def emit(self, body: Body) -> None:
        if isinstance(body, Command) and body.task:
            body = self.crew.claimed(body)
        self._out.append(Publish(body))

    def touch(self) -> None:
        """This robot's own protocol state changed (a bid recorded...): decide again."""
        self._local += 1

    @property
    def message_strategy(self) -> str | None:
        """The strategy's name when it has messages of its own (the runtime subscribes to
        them, protocol.keys.KeySpace.robot_keyexprs), else None."""
        return self.view.strategy if self.strategy.has_messages else None

    def listen(self, family: str, task: str, on: bool) -> None:
        key = (family, task)
        if on and key not in self._listening:
            self._listening.add(key)
            self._out.append(Listen(task, True, family))
        elif not on and key in self._listening:
            self._listening.discard(key)
            self._out.append(Listen(task, False, family))

    def my_coalitions(self) -> list[Coalition]:
        key = (self.b.version, self._local)
        if self._mine_key != key:
            self._mine = sorted(self.b.commitments(self.me),
                                key=lambda c: (c.formed_at, c.auction_id))
            self._mine_key = key
        return [c for c in self._mine if c.live and self.me in c.members]

    def free(self) -> bool:
        """In no coalition, round or bid of its own: the robot selects its next task."""
        return not self.my_coalitions() and self.auctioneer.round is None \
            and self.bidder.pending is None

    def empty(self) -> bool:
        """Its battery ran out: the body cannot move, so it takes no task (it cannot even
        reach a charger; docs/world.md)."""
        return self.body.battery <= 0.0 and self.started

    def roles(self, task_id: str) -> tuple[Role, ...]:
        """The task's roles, the first grown by the robots the world found missing."""
        task = self.b.tasks[task_id].task
        roles = list(task.roles)
        extra = self.b.tasks[task_id].reqno_hint - task.reqno
        if extra > 0:  # the world found the box heavier than planned: more of the first role
            roles[0] = Role(caps=roles[0].caps, count=roles[0].count + extra)
        return tuple(roles)

    def required(self, task_id: str) -> list[int]:
        return [r.count for r in self.roles(task_id)]

    def reqno(self, task_id: str) -> int:
        return sum(self.required(task_id))

    # ================================================================== event handlers
    def _on_body(self, ev: BodyUpdate) -> None:
        bd = self.body
        bd.x, bd.y, bd.battery, bd.moving, bd.carrying, bd.stopped, bd.task = (
            ev.x, ev.y, ev.battery, ev.moving, ev.carrying, ev.stopped, ev.task)
        self.crew.on_body()

    def _on_world(self, ev: TaskEvent, at: float) -> None:
        if ev.task not in self.b.tasks:
            return
        ts = self.b.tasks[ev.task]
        self.b.world_time = max(self.b.world_time, at)
        self._apply_world(ev, ts, at)
        self.giveup.note_world(ev)
        self.crew.on_world(ev, is_obstruction(ev))
        if self.bidder.deferred:  # calls for bids that waited for this world news
            self.bidder.answer_deferred()

    def _apply_world(self, ev: TaskEvent, ts: TaskState, at: float) -> None:
        if ev.state == "achieved":
            if self.b.mark_achieved(ev.task, at):
                self.cls.touch_achieved(ev.task)
                self.keeper.shadowed.pop(ev.task, None)
                self.crew.task_finished(ev.task)
        elif ev.state == "started":
            if ts.started_at < 0:
                ts.started_at = at
                self.b.version += 1
            self._set_world_robots(ts, ev.robots)
        if ev.state == "interrupted":
            self._set_world_robots(ts, ev.robots)  # (those it names are the ones left on it)
        if ev.state in ("started", "progress"):
            # (an empty list is news too: whoever worked it left, and a robot that gave it up
            # and drove away was otherwise believed on it for ever, so nobody took it)
            self._set_world_robots(ts, ev.robots)
            if ev.robots and at >= ts.progress_at:  # (no version bump: a strategy reads it
                ts.progress_at, ts.progress_by = at, ev.robots  # at its next decision)
            self.keeper.yield_to_working(ev.task, {r for r in ev.robots if r in self.b.alive})
            if not ev.robots and ts.started_at >= 0 and self.b.live_coalition(ev.task) is None:
                self.keeper.unstart(ts)  # nobody on it, nobody holds it
        if ev.state == "blocked" and ev.reqno > 0:
            if ev.reqno > ts.reqno_hint:
                ts.reqno_hint = ev.reqno
                c = self.b.live_coalition(ev.task)
                if c is not None and not c.complete(self.required(ev.task)):
                    c.move("short", self.now)
                self.b.version += 1

    def _set_world_robots(self, ts: TaskState, robots: tuple[str, ...]) -> None:
        if ts.world_robots != robots:
            ts.world_robots = robots
            self.cls.touch(ts.task.id)  # who works on it decides whether it is in execution

    def _on_message(self, sender: str, body: Body) -> None:
        match body:
            case Status():
                self.b.update_peer(body, self.now)
                self.crew.peer_moved(sender)
            case Auction():
                self.bidder.on_auction(sender, body)
            case Bid():
                self.auctioneer.record(sender, body.auction_id, body.cost)
            case NoBid():
                self.auctioneer.record(sender, body.auction_id, None)
            case Award():
                self.keeper.apply_award(sender, body)
            case Join():
                self.keeper.on_join(sender, body)
            case Leave():
                self.keeper.on_leave(sender, body)
            case Extension():
                self._on_extension(sender, body)
            case _:
                pass  # (an Intent is announced before the matching single-member Award)

    def _on_extension(self, sender: str, body: Extension) -> None:
        if body.strategy != self.view.strategy:
            return  # (another strategy's: its robots read it)
        try:
            data = extension.unpack(body.body)
        except ProtocolError:
            self.rejected_extensions += 1  # a peer's bug: dropped, as the bus drops bad bytes
            return
        self.strategy.on_message(sender, body.kind, body.task, data, self.now)
        self.touch()

    def _on_peer_lost(self, node: str) -> None:
        if not self.b.peer_lost(node):
            return
        self.keeper.peer_lost(node)
        self.bidder.forget_auctioneer(node)
        for t in self.b.tasks:
            self.cls.touch(t)

    # ================================================================== decisions
    def _decide(self) -> None:
        self.decisions += 1
        now = self.now
        self.crew.tick()
        self.auctioneer.close_due()
        if self.bidder.pending is not None and now >= self.bidder.pending[2]:
            self.bidder.pending = None
        if self.bidder.deferred:
            self.bidder.answer_deferred()
        self.keeper.expire_early()
        self.bidder.expire_auctions()
        self.giveup.check()
        self.giveup.acquiesce()
        self.keeper.lead()
        self.keeper.start_due()
        if self.b.closed:  # (an award for one may have come from a call made before it closed)
            self.keeper.withdraw_closed(self.b.closed)
        if self.crew.ready_said:
            self.crew.repeat_ready()
        if self._listening:
            self._drop_stale_listens()
        if self.free():
            self._select()
            self._park()
        self.heartbeat.beat()
        self._request_wakeup(self.free())

    def _select(self) -> None:
        now = self.now
        if self.empty():
            self.waiting = None
            return
        sel = self.strategy.select(now)
        # (a strategy with task lists of its own may still name an optional task that closed)
        if sel is None or sel.task in self.b.closed or not self.auctioneer.may_retry(sel.task):
            self.waiting = None
            return
        if self.b.winning_auction(sel.task) is not None or \
                self.b.live_coalition(sel.task) is not None:
            return  # someone leads it already; we answered (or will answer) its call
        if sel.lead:
            self.auctioneer.open(sel.task)
        elif self.waiting is None or self.waiting[0] != sel.task:
            self.waiting = (sel.task, now + self.config.lead_grace)
        elif now >= self.waiting[1]:
            self.auctioneer.open(sel.task)  # the designated lead stayed silent: take the lead

    def _park(self) -> None:
        """Idle and nothing to do: where the strategy wants it to wait for its next task
        (`Strategy.standby`), else out of the drop zones still in use (agent.parking)."""
        if not self.free() or self.waiting is not None or self.mission.zero_travel \
                or self.body.moving or self.empty():
            return  # (`_select` may just have taken a task: its commands must stand)
        spot = self.strategy.standby(self.now)
        if spot is not None:
            if spot != self._parked:
                self._parked = spot
                self.emit(Command(robot=self.me, kind="goto", x=spot[0], y=spot[1]))
            return
        zones = {s.task.target for s in self.b.tasks.values()
                 if not s.achieved and s.task.target and s.task.type in ("push", "carry")}
        spot = park_spot(self.mission, self.body.pos, self._radius, zones)
        if spot is not None and spot != self._parked:
            self._parked = spot
            self.emit(Command(robot=self.me, kind="goto", x=spot[0], y=spot[1]))

    def _drop_stale_listens(self) -> None:
        """Stop hearing a task's joins once it can no longer concern us."""
        r, pending = self.auctioneer.round, self.bidder.pending
        for family, task in list(self._listening):
            if family != "join":
                continue
            if (r and r.task == task) or (pending and pending[0] == task):
                continue
            c = self.b.live_coalition(task)
            if c is None or self.me not in c.members:
                self.listen("join", task, False)

    def _request_wakeup(self, selecting: bool) -> None:
        now = self.now
        # The strategy's times (plan starts and ends) matter only to a robot that selects: a
        # committed one hears of its task's end, or any change to its coalition, as an event;
        # unless the strategy asks to be woken while busy (an acquiescence that falls due).
        asks = selecting or self.strategy.wakes_when_busy
        times = list(self.strategy.wakeups(now)) if self.started and asks else []
        if self.waiting is not None:
            times.append(self.waiting[1])
        for part in (self.auctioneer, self.bidder, self.crew, self.heartbeat, self.keeper):
            times += part.wake_times()
        future = [t for t in times if t > now + 1e-9]
        if not future:
            return
        at = min(future)
        if at < self._wake_at or self._wake_at <= now:
            self._wake_at = at
            self._out.append(WakeUp(at))

    # ================================================================== for the runtime
    def status(self) -> Status:
        return self.heartbeat.status()

    def snapshot(self) -> Snapshot:
        """This robot's beliefs, for a restarted peer (`get snapshot/*`)."""
        return snapshots.snapshot(self)

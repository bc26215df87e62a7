"""The decision core of one robot: events in, actions out (sans-IO, docs/architecture.md §2, §5).

It owns the protocol mechanics around a pluggable strategy: answering calls for bids, running
its own auctions, forming, repairing and disbanding coalitions, the synchronised start, driving
its body through the execution controllers, and the status heartbeat. It never reads a clock,
never sleeps and never touches a socket; the same events in the same order give the same actions.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterable
from dataclasses import replace

from missions.model import Mission, distance
from protocol.messages import (RELEASING_KINDS, Auction, Award, Bid, Body, Command, Intent, Join,
                               Leave, Member, NoBid, Role, Snapshot, Status, TaskBelief,
                               TaskEvent)

from .auction import Round, missing_roles
from .beliefs import Beliefs, OpenAuction, TaskState
from .classify import Classifier
from .coalition import Coalition, robot_sort_key
from .costs import task_cost
from . import strategies
from .events import (Action, BodyUpdate, Event, Listen, PeerJoined, PeerLost, PeerMessage,
                     Publish, Resync, Start, Tick, WakeUp, WorldObjects, WorldTask)
from .execution import Body as BodyState
from .execution import Controller
from .strategy import CoreConfig, Strategy, View
from .parking import park_spot
from .watchdog import TRAVEL_ALLOWANCE, StallWatch, is_obstruction

# sim s after a command for a task before a body not on that task counts as refused (the
# command and the body's report take a round trip through the bus and the world)
RESEND_AFTER = 2.0
EARLY_KEEP = 30.0  # sim s a join or leave waits for the award it overtook


def coalition_order(c: Coalition) -> tuple[float, str]:
    """Conflict rule between two coalitions for one task: the cheaper (its slowest member's
    cost) wins, then the lower leader id."""
    return (round(max(c.costs.values(), default=0.0), 9), robot_sort_key(c.leader))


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
        rt = mission.robot_type(robot)
        pose = mission.robot_by_id[robot].pose
        self.body = BodyState(pose[0], pose[1], rt.battery.capacity)
        self.view = View(mission, robot, self.b, self.cls, self.body, self.config,
                         rng=random.Random(f"{seed}:{robot}"))
        self.strategy: Strategy = spec.make(self.view, spec.defaults() if options is None
                                            else options)
        self.round: Round | None = None
        self.pending: tuple[str, str, float] | None = None  # (task, auction id, forget at)
        self.waiting: tuple[str, float] | None = None  # (task, take the lead at)
        # task -> (not before, belief version then): a failed round is retried once something
        # changed (and the short backoff passed), or after the long retry period regardless.
        self.backoff: dict[str, tuple[float, int]] = {}
        self.controllers: dict[str, Controller] = {}  # coalition auction id -> controller
        self.queued: list[str] = []  # coalition ids joined for after the current task
        # Joins and leaves that overtook their award (another path): auction id -> (when the
        # first came, the messages), replayed when the award arrives, forgotten EARLY_KEEP s
        # later if it never does (its auctioneer died, or it was for a round we missed).
        self._early: dict[str, tuple[float, list[tuple[str, Join | Leave]]]] = {}
        self._commanded: dict[str, float] = {}  # coalition -> when we last commanded work for it
        # coalition id -> (when we last said ready, wait before saying it again)
        self._ready_said: dict[str, tuple[float, float]] = {}
        # task -> a coalition of others that lost a conflict in our view only: if the winner
        # turns out to be gone (its member's death reached us after the loser's award), the
        # loser is the one working.
        self._shadowed: dict[str, Coalition] = {}
        # coalition id -> members we removed from it because their token vanished: one of
        # them back with a snapshot that still holds it was cut off, not dead (_back_in)
        self._lost_from: dict[str, set[str]] = {}
        self.watch = StallWatch(mission, rt.speed, self.config.stall_after)
        self._radius = rt.radius
        self._parked: tuple[float, float] | None = None  # the last parking spot it went to
        self._world_note: dict[str, str] = {}  # task -> the world's last blocked/interrupted detail
        self._listening: set[tuple[str, str]] = set()  # (family, task) subscriptions asked for
        self._deferred: dict[str, OpenAuction] = {}  # calls for bids newer than our world view
        self.started = False
        self.now = 0.0
        self._seq = 0
        self._next_status = 0.0
        self._status_sig: tuple | None = None
        self._status_at = -math.inf  # when the last status went out
        self._status_pending = False  # a change waits for the end of status_min_gap
        self._wake_at = math.inf
        self._out: list[Action] = []
        self._local = 0  # bumped when this robot's own protocol state changes
        self._mine_key: tuple | None = None
        self._mine: list[Coalition] = []
        self.decisions = 0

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
        return self._out

    def _ingest(self, ev: Event) -> bool:
        """Apply one event; True when it may change what this robot decides."""
        self.now = ev.now
        before = (self.b.version, self._local)
        match ev:
            case Start():
                self._on_start(ev)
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
                    self._merge_snapshot(snap)
                self._resume_controllers()
            case Tick():
                pass
        if isinstance(ev, (PeerMessage, WorldTask)):
            if before == (self.b.version, self._local):
                return False  # bids for others' rounds, statuses...: nothing we decide on
            if before[1] == self._local and self._committed_elsewhere(ev):
                return False  # others' tasks changed, but we are busy with ours
            if before[1] == self._local and self._others_forming(ev):
                return False
        return True

    def _others_forming(self, ev: PeerMessage | WorldTask) -> bool:
        """A free robot hearing other robots form a coalition it is not part of: the team
        follows one assignment, so this changes nothing for it (if views diverged, the next
        world event, timer or the stall fallback makes it look again)."""
        if not isinstance(ev, PeerMessage) or not isinstance(ev.body, (Award, Join, Intent)):
            return False
        if not self._free():
            return False
        body = ev.body
        if self.waiting is not None and self.waiting[0] == body.task:
            return False
        return not (isinstance(body, Award) and any(m.robot == self.me for m in body.members))

    def _committed_elsewhere(self, ev: PeerMessage | WorldTask) -> bool:
        """Busy with a coalition (no round, bid or wait of our own) and `ev` is about another
        task: nothing in it can change what we do before our task ends."""
        if self.round is not None or self.pending is not None or self.waiting is not None:
            return False
        mine = self._my_coalitions()
        if not mine:
            return False
        task = ev.event.task if isinstance(ev, WorldTask) else getattr(ev.body, "task", None)
        return task is not None and all(c.task != task for c in mine)

    def _emit(self, body: Body) -> None:
        if isinstance(body, Command) and body.task:
            body = self._claimed(body)
        self._out.append(Publish(body))

    def _claimed(self, cmd: Command) -> Command:
        """A command for a task names the coalition it works for and its members: the world
        lets one coalition at a time work a task (world.claims)."""
        for c in self._my_coalitions():
            if c.task == cmd.task and c.auction_id in self.controllers:
                if cmd.kind not in RELEASING_KINDS:
                    self._commanded[c.auction_id] = self.now
                return replace(cmd, coalition=c.auction_id,
                               members=tuple(sorted(c.members, key=robot_sort_key)))
        return cmd

    def _refused(self, c: Coalition) -> bool:
        """The body is not on the task we last commanded it for, RESEND_AFTER after: the world
        refused the command (another coalition still held the task then)."""
        sent = self._commanded.get(c.auction_id)
        task = self.body.task
        if sent is None or task is None or task == c.task or self.now - sent < RESEND_AFTER:
            return False
        self._commanded[c.auction_id] = self.now
        return True

    # ================================================================== event handlers
    def _on_start(self, ev: Start) -> None:
        self.started = True
        for snap in ev.snapshots:
            self._merge_snapshot(snap)

    def _on_body(self, ev: BodyUpdate) -> None:
        bd = self.body
        bd.x, bd.y, bd.battery, bd.moving, bd.carrying, bd.stopped, bd.task = (
            ev.x, ev.y, ev.battery, ev.moving, ev.carrying, ev.stopped, ev.task)
        for c in self._my_coalitions():
            ctl = self.controllers.get(c.auction_id)
            if ctl is None or c.auction_id in self.queued:
                continue
            was_ready = ctl.ready
            for cmd in ctl.on_body(bd, self.now):
                self._emit(cmd)
            if self._refused(c):  # the world held our command back: ask again (world.claims)
                for cmd in ctl.resume(bd, self.now):
                    self._emit(cmd)
            self.watch.body(c.auction_id, ctl, bd, self.now)
            if ctl.ready and not was_ready:
                self._announce_ready(c)

    def _on_world(self, ev: TaskEvent, at: float) -> None:
        if ev.task not in self.b.tasks:
            return
        ts = self.b.tasks[ev.task]
        self.b.world_time = max(self.b.world_time, at)
        self._apply_world(ev, ts, at)
        if ev.state in ("blocked", "interrupted") and ev.detail:
            self._world_note[ev.task] = ev.detail
        elif ev.state in ("started", "achieved"):
            self._world_note.pop(ev.task, None)
        for aid, ctl in list(self.controllers.items()):
            if ctl.task.id == ev.task and aid not in self.queued:
                for cmd in ctl.on_world(ev, self.body, self.now):
                    self._emit(cmd)
                self.watch.world(aid, ev.state, ev.progress, self.now, is_obstruction(ev))
        if self._deferred:  # calls for bids that waited for this world news
            self._answer_deferred()

    def _apply_world(self, ev: TaskEvent, ts, at: float) -> None:
        if ev.state == "achieved":
            if self.b.mark_achieved(ev.task, at):
                self.cls.touch_achieved(ev.task)
                self._task_finished(ev.task)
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
            self._yield_to_working(ev.task, {r for r in ev.robots if r in self.b.alive})
            if not ev.robots and ts.started_at >= 0 and self.b.live_coalition(ev.task) is None:
                self._unstart(ts)  # nobody on it, nobody holds it
        if ev.state == "blocked" and ev.reqno > 0:
            if ev.reqno > ts.reqno_hint:
                ts.reqno_hint = ev.reqno
                c = self.b.live_coalition(ev.task)
                if c is not None and not c.complete(self._required(ev.task)):
                    c.move("short", self.now)
                self.b.version += 1

    def _set_world_robots(self, ts, robots: tuple[str, ...]) -> None:
        if ts.world_robots != robots:
            ts.world_robots = robots
            self.cls.touch(ts.task.id)  # who works on it decides whether it is in execution

    def _yield_to_working(self, task: str, working: set[str]) -> None:
        """The world counts live robots on `task` that are in none of our coalitions for it:
        views diverged (a link lost for a while, a death that was not one). Theirs is the one
        working, so ours withdraws rather than fight over the object they hold."""
        if not working:
            return
        for c in self.b.coalitions_for(task):
            if not working & c.members.keys():
                self._disband(c, reason="withdrawn", announce=self.me in c.members)
        if task in self._shadowed and self.b.live_coalition(task) is None:
            self._restore_shadowed(task)

    def _on_message(self, sender: str, body: Body) -> None:
        match body:
            case Status():
                self.b.update_peer(body, self.now)
            case Auction():
                self._on_auction(sender, body)
            case Bid():
                if self.round and self.round.auction_id == body.auction_id:
                    self.round.record_bid(sender, body.cost)
                    self._local += 1
            case NoBid():
                if self.round and self.round.auction_id == body.auction_id:
                    self.round.record_no_bid(sender)
                    self._local += 1
            case Award():
                self._apply_award(sender, body)
            case Join():
                self._on_join(sender, body)
            case Leave():
                self._on_leave(sender, body)
            case Intent():
                pass  # announced before the matching single-member Award
            case _:
                pass

    def _on_peer_lost(self, node: str) -> None:
        if not self.b.peer_lost(node):
            return
        for c in list(self.b.coalitions.values()):
            if c.live and node in c.members:
                self._lost_from.setdefault(c.auction_id, set()).add(node)
                self._remove_member(c, node)
        for task in list(self.b.auctions):
            for aid, oa in list(self.b.auctions[task].items()):
                if oa.auctioneer == node:
                    self.b.drop_auction(task, aid)
                    self.cls.touch(task)
                    if self.pending and self.pending[1] == aid:
                        self.pending = None
        self._reclassify_all()

    # ================================================================== auctions (bidder)
    def _on_auction(self, sender: str, a: Auction) -> None:
        if a.task not in self.b.tasks:
            return
        if a.cancel:
            self.b.drop_auction(a.task, a.auction_id)
            self.cls.touch(a.task)
            if self.pending and self.pending[1] == a.auction_id:
                self.pending = None
                if self.b.winning_auction(a.task) is None:  # it failed: do not retry at once
                    self._back_off(a.task)
            return
        if self.b.achieved(a.task) or sender not in self.b.alive:
            return  # (a dead auctioneer's last call, delivered late: nobody will award it)
        oa = self.b.add_auction(a, sender, self.now)
        self.cls.touch(a.task)
        if self.waiting and self.waiting[0] == a.task:
            self.waiting = None
        r = self.round
        if r is not None and r.task == a.task and not r.recruit:
            my = self.b.auctions.get(a.task, {}).get(r.auction_id)
            if my is not None and my.order <= oa.order:
                return  # ours wins (lower cost, then lower id): theirs will be withdrawn
            self._cancel_round()
        if a.basis > self.b.world_time + 1e-9:
            self._deferred[a.auction_id] = oa  # answer once we know what the auctioneer knew
            return
        self._respond(oa)

    def _answer_deferred(self, force: bool = False) -> None:
        for aid, oa in list(self._deferred.items()):
            live = self.b.auctions.get(oa.task, {}).get(aid) is oa
            if not live:
                del self._deferred[aid]
            elif force or self.now >= oa.deadline or oa.basis <= self.b.world_time + 1e-9:
                del self._deferred[aid]
                self._respond(oa)

    def _respond(self, oa: OpenAuction) -> None:
        win = self.b.winning_auction(oa.task)
        quiet = self._settled_in_coalition()
        if self._empty():
            self._emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason="battery"))
            return
        if win is not None and win.auction_id != oa.auction_id:
            if not quiet:
                self._emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason="withdrawn"))
            return
        dec = self.strategy.bid(oa, self.now)
        if not dec.bids and (quiet or dec.reason == "unsuitable"):
            return  # the auctioneer does not wait for us: it knows we are committed, or unfit
        if dec.bids and self.round is not None and self.round.task != oa.task:
            if not self._grr_prefers(oa, self.round):
                dec = replace(dec, role=-1, reason="busy")
            else:
                self._cancel_round()
        if dec.bids and self.pending is not None and self.pending[1] != oa.auction_id:
            dec = replace(dec, role=-1, reason="busy")
        if dec.bids:
            self._listen("join", oa.task, True)  # a possible member: hear the others join
            self._emit(Bid(task=oa.task, auction_id=oa.auction_id, role=dec.role,
                           cost=min(dec.cost, 1e8)))
            self.pending = (oa.task, oa.auction_id,
                            max(oa.deadline, self.now) + self.config.award_timeout)
        else:
            self._emit(NoBid(task=oa.task, auction_id=oa.auction_id, reason=dec.reason or "other"))

    def _settled_in_coalition(self) -> bool:
        """In a coalition formed long enough ago that every auctioneer knows it (so none
        waits for our answer): refusals can stay unsaid."""
        mine = self._my_coalitions()
        return bool(mine) and all(self.now - c.formed_at >= self.config.quiet_after
                                  for c in mine)

    def _listen(self, family: str, task: str, on: bool) -> None:
        key = (family, task)
        if on and key not in self._listening:
            self._listening.add(key)
            self._out.append(Listen(task, True, family))
        elif not on and key in self._listening:
            self._listening.discard(key)
            self._out.append(Listen(task, False, family))

    def _drop_stale_listens(self) -> None:
        """Stop hearing a task's joins once it can no longer concern us."""
        for family, task in list(self._listening):
            if family != "join":
                continue
            if (self.round and self.round.task == task) or (self.pending and
                                                            self.pending[0] == task):
                continue
            c = self.b.live_coalition(task)
            if c is None or self.me not in c.members:
                self._listen("join", task, False)

    def _expire_auctions(self) -> None:
        """Forget other robots' calls for bids that ended without an award we saw (their
        auctioneer died, or the award was lost): they must not block the task for ever. Early
        joins and leaves whose award never came go too."""
        if self._early:
            for aid in [a for a, (at, _) in self._early.items() if self.now - at > EARLY_KEEP]:
                del self._early[aid]
        limit = self.config.award_timeout
        for task in list(self.b.auctions):
            for aid, oa in list(self.b.auctions[task].items()):
                if oa.auctioneer != self.me and self.now > oa.deadline + limit:
                    self.b.drop_auction(task, aid)
                    self.cls.touch(task)

    def _back_off(self, task: str) -> None:
        self.backoff[task] = (self.now + self.config.retry_backoff, self.b.version)

    def _may_retry(self, task: str) -> bool:
        entry = self.backoff.get(task)
        if entry is None:
            return True
        until, version = entry
        if self.now >= until + self.config.retry_period or \
                (self.now >= until and self.b.version != version):
            del self.backoff[task]
            return True
        return False

    def _grr_prefers(self, other: OpenAuction, mine: Round) -> bool:
        """Greatest Resource Requirement first between auctions for different tasks; between
        equal requirements the auction order (cost, then auctioneer id) decides, so that two
        auctioneers who each need the other never both hold out."""
        a, b = self._reqno(other.task), self._reqno(mine.task)
        if a != b:
            return a > b
        own = self.b.auctions.get(mine.task, {}).get(mine.auction_id)
        return own is not None and other.order < own.order

    # ================================================================== auctions (auctioneer)
    def _open(self, task_id: str, recruit_for: Coalition | None = None) -> None:
        self.waiting = None  # (a wait left from before would make us take the lead at once)
        task = self.b.tasks[task_id].task
        rt = self.mission.robot_type(self.me)
        free_at, pos = self.view.my_free_at(self.now)
        cost = min(task_cost(self.mission, rt, pos, free_at, self.now, task), 1e8)
        self._seq += 1
        aid = f"{task_id}.{self.me}.{self._seq}"
        if recruit_for is not None:
            roles, role_map = missing_roles(task, recruit_for.missing(self._required(task_id)))
        else:
            roles, role_map = self._roles(task_id), tuple(range(len(task.roles)))
        can_fill = any(rt.has_all(r.caps) for r in roles)
        if recruit_for is None and task.reqno == 1 and can_fill and self._reqno(task_id) == 1:
            # Algorithm 3: "directly begin execution" when one robot suffices.
            self._emit(Intent(task=task_id, cost=cost))
            award = Award(task=task_id, auction_id=aid, members=(Member(robot=self.me, role=0, cost=cost),))
            self._emit(award)
            self._apply_award(self.me, award)
            return
        deadline = self.now + self.config.auction_timeout
        a = Auction(task=task_id, auction_id=aid, roles=roles, deadline=deadline, cost=cost,
                    basis=self.b.world_time)
        self._listen("bid", task_id, True)
        self._listen("join", task_id, True)
        self._emit(a)
        self.b.add_auction(a, self.me, self.now)
        self.cls.touch(task_id)
        members = set(recruit_for.members) if recruit_for else set()
        expected = self.strategy.expected_bidders(task_id, roles, self.now) - members
        self.round = Round(task_id, aid, roles, role_map, deadline, expected,
                           recruit=recruit_for is not None, members=frozenset(members))
        if can_fill and recruit_for is None:
            self.round.record_bid(self.me, cost)
        self.waiting = None
        if self.round.complete(self.b.alive):
            self._close_round()

    def _cancel_round(self) -> None:
        r = self.round
        if r is None:
            return
        self.round = None
        self._listen("bid", r.task, False)
        self._emit(Auction(task=r.task, auction_id=r.auction_id, roles=r.roles,
                           deadline=r.deadline, cost=0.0, cancel=True))
        self.b.drop_auction(r.task, r.auction_id)
        self.cls.touch(r.task)

    def _close_round(self) -> None:
        r = self.round
        assert r is not None
        chosen = r.award(self.mission, self.b.alive)
        if chosen is None or self.b.achieved(r.task):
            self._cancel_round()
            self._back_off(r.task)
            return
        self.round = None
        self._listen("bid", r.task, False)
        if r.recruit:
            c = self.b.live_coalition(r.task)
            if c is None:
                self._cancel_round()
                return
            old = [Member(robot=rb, role=role, cost=c.costs.get(rb, 0.0))
                   for rb, role in c.members.items()]
            chosen = sorted(old + chosen, key=lambda mb: robot_sort_key(mb.robot))
            award = Award(task=r.task, auction_id=r.auction_id, members=tuple(chosen),
                          coalition=c.auction_id)
        else:
            award = Award(task=r.task, auction_id=r.auction_id, members=tuple(chosen))
        self._emit(award)
        self._apply_award(self.me, award)

    # ================================================================== coalitions
    def _apply_award(self, sender: str, aw: Award) -> None:
        if aw.task not in self.b.tasks or self.b.achieved(aw.task):
            return
        if not aw.coalition and self.b.known_coalition(aw.auction_id):
            return  # a copy of an award we already applied
        self.b.drop_auction(aw.task, aw.auction_id)
        if self.pending and self.pending[1] == aw.auction_id:
            self.pending = None
        members = {m.robot: m.role for m in aw.members if m.robot in self.b.alive}
        if not members:
            return  # it reached us after all its members died: nobody holds the task
        costs = {m.robot: m.cost for m in aw.members}
        grown = self.b.coalitions.get(aw.coalition) if aw.coalition else None
        if grown is not None and grown.live:  # a leader's recruits complete its coalition
            for rb, role in members.items():
                if rb not in grown.members:
                    grown.members[rb] = role
                    grown.costs[rb] = costs.get(rb, 0.0)
            grown.leader = sender
            if grown.state == "short" and grown.complete(self._required(aw.task)):
                grown.move("assembling", self.now)
            c = grown
            if self.me in c.members and self.me in c.ready and c.auction_id in self.controllers:
                self._say_ready(c)  # the newcomers could not hear our earlier ready
        elif aw.coalition and self.b.known_coalition(aw.coalition):
            return  # completes a coalition that is gone already
        else:
            cid = aw.coalition or aw.auction_id  # (recruits for one we never heard of: adopt it)
            # The leader recruits, disbands and enforces time limits, so it must be a member:
            # an auctioneer that did not award itself hands that to the lowest member id.
            leader = sender if sender in members else min(members, key=robot_sort_key)
            c = Coalition(aw.task, cid, leader=leader, members=members, costs=costs,
                          since=self.now, formed_at=self.now)
            if not c.complete(self._required(aw.task)):
                c.move("short", self.now)  # a member died while the award was on its way
            self.b.coalitions[cid] = c
            for other in [o for o in self.b.coalitions_for(aw.task) if o is not c]:
                loser = c if self._conflict_key(c) > self._conflict_key(other) else other
                if self.me not in loser.members:
                    self._shadowed[aw.task] = loser
                self._disband(loser, reason="withdrawn", announce=self.me in loser.members)
                if loser is c:
                    self.cls.touch(aw.task)
                    return
        self.b.version += 1
        self.cls.touch(aw.task)
        if self.me in c.members and c.auction_id not in self.controllers:
            self._join(c)
        for early_sender, msg in self._early.pop(c.auction_id, (0.0, []))[1]:
            if isinstance(msg, Join):
                self._on_join(early_sender, msg)
            else:
                self._on_leave(early_sender, msg)
        self._maybe_start(c)

    def _join(self, c: Coalition) -> None:
        self.waiting = None  # busy now: a wait for a lead is over (see _select)
        others = [o for o in self._my_coalitions() if o is not c]
        if others and all(o.state == "short" and self.b.tasks[o.task].started_at < 0
                          for o in others):
            for o in others:  # stuck waiting for recruits: yield to the task we were awarded
                self._emit(Leave(task=o.task, auction_id=o.auction_id, reason="yield"))
                self._remove_member(o, self.me)
            others = []
        if others:
            cur = others[0]
            # A busy robot bids for its planned next task (from its current task's end point,
            # docs/architecture.md §5) only once its current one executes (dptss.bid), and
            # takes the award as its next task then; any other award it declines. (Queueing
            # behind a task still forming made coalitions wait for members that came late.)
            if cur.state == "executing" and len(others) == 1 \
                    and not self.queued and self.strategy.plans_ahead:
                self.queued.append(c.auction_id)  # my next task, after the current one
            else:
                self._emit(Leave(task=c.task, auction_id=c.auction_id, reason="declined"))
                self._remove_member(c, self.me)
                return
        task = self.b.tasks[c.task].task
        role = c.members[self.me]
        partner = next((r for r, ro in sorted(c.members.items()) if r != self.me and ro != role),
                       "")
        meet = self.b.peers[partner].pos if partner in self.b.peers else None
        order = sorted(c.members, key=robot_sort_key)
        ctl = Controller(self.mission, self.me, task, role=role, partner=partner, meet=meet,
                         objects=self.b.objects, slot=order.index(self.me), slots=len(order))
        self.controllers[c.auction_id] = ctl
        c.joined.add(self.me)
        if c.auction_id not in self.queued:
            for cmd in ctl.begin(self.body):
                self._emit(cmd)
        if c.state == "awarded":
            c.move("assembling", self.now)
        if ctl.ready and c.auction_id not in self.queued:
            c.ready.add(self.me)
            self._say_ready(c)
        else:
            self._emit(Join(task=c.task, auction_id=c.auction_id, role=c.members[self.me],
                            ready=False))

    def _announce_ready(self, c: Coalition) -> None:
        c.ready.add(self.me)
        self._say_ready(c)
        self._maybe_start(c)

    def _say_ready(self, c: Coalition, wait: float | None = None) -> None:
        self._ready_said[c.auction_id] = (self.now, self.config.join_repeat if wait is None
                                          else wait)
        self._emit(Join(task=c.task, auction_id=c.auction_id, role=c.members[self.me], ready=True))

    def _repeat_ready(self) -> None:
        """Say ready again in every coalition the world has not yet seen start, at growing
        intervals: a member that lost our join waits for it (one that joined late hears it
        again at once, `_on_join`)."""
        said = self._ready_said
        mine = {c.auction_id: c for c in self._my_coalitions()}
        for aid in list(said):
            c = mine.get(aid)
            if c is None or self.me not in c.ready or self.b.tasks[c.task].started_at >= 0 \
                    or len(c.members) < 2:  # (alone in it: nobody waits to hear it)
                del said[aid]
                continue
            at, wait = said[aid]
            if self.now - at >= wait:
                self._say_ready(c, min(2 * wait, self.config.join_repeat_max))

    def _on_join(self, sender: str, j: Join) -> None:
        c = self.b.coalitions.get(j.auction_id)
        if c is None and j.auction_id not in self.b.ended:
            # overtook its award (another sender, another path): replay it once that arrives
            self._early.setdefault(j.auction_id, (self.now, []))[1].append((sender, j))
            return
        if c is None or not c.live or sender not in c.members:
            return
        if sender not in c.joined and self.me in c.ready and c.auction_id in self._ready_said:
            # It listens to the task's joins since before it joined, but perhaps not since
            # before our ready went out: say it again, once, for it.
            self._say_ready(c)
        c.joined.add(sender)
        if j.ready:
            c.ready.add(sender)
        if c.state == "awarded":
            c.move("assembling", self.now)
        self._maybe_start(c)

    def _maybe_start(self, c: Coalition) -> None:
        """Synchronised start: the task begins once every role is filled and present."""
        if not c.live:
            return
        # A coalition whose task the world already saw started (it lost a member and recruited)
        # resumes as soon as it is complete again: a late joiner cannot have heard the original
        # members' ready announcements, and need not wait for them.
        if c.state != "executing" and (c.all_ready() or self.b.tasks[c.task].started_at >= 0) \
                and c.complete(self._required(c.task)):
            c.move("executing", self.now)
            self.b.version += 1
        if c.state == "executing" and self.me in c.members:
            ctl = self.controllers.get(c.auction_id)
            if ctl is not None and ctl.phase == "ready" and c.auction_id not in self.queued:
                for cmd in ctl.start(self.body, self.now):
                    self._emit(cmd)

    def _on_leave(self, sender: str, lv: Leave) -> None:
        c = self.b.coalitions.get(lv.auction_id)
        if c is None and lv.auction_id and lv.auction_id not in self.b.ended:
            self._early.setdefault(lv.auction_id, (self.now, []))[1].append((sender, lv))
            return
        if c is None or not c.live:
            return
        if lv.reason in ("disband", "timeout") and sender == c.leader:
            if lv.reason == "timeout":
                self.b.penalize(c.task, c.members)
            self._disband(c, reason=lv.reason, announce=False)
        elif sender in c.members:
            if lv.reason == "stalled":  # it failed this task: others come first
                self.b.penalize(c.task, (sender,))
            self._remove_member(c, sender)

    def _remove_member(self, c: Coalition, robot: str) -> None:
        c.remove(robot)
        if robot == self.me:
            self._drop_controller(c)
        if not c.members:
            c.move("disbanded", self.now)
            if not self._restore_shadowed(c.task):
                self._release_if_abandoned(c)
        else:
            if c.leader not in c.members:
                c.leader = min(c.members, key=robot_sort_key)
            if not c.complete(self._required(c.task)):
                c.move("short", self.now)
        self.b.version += 1
        self.cls.touch(c.task)

    def _restore_shadowed(self, task_id: str) -> bool:
        """The coalition that won a conflict in our view died out: bring back the one it beat
        (its robots never heard of our verdict and went on), if they are alive."""
        old = self._shadowed.pop(task_id, None)
        if old is None or self.b.achieved(task_id) or self.b.live_coalition(task_id):
            return False
        members = {r: role for r, role in old.members.items() if r in self.b.alive}
        working = set(self.b.tasks[task_id].world_robots) & members.keys()
        if not working:  # only the world's word shows they went on (or they withdrew)
            self._shadowed[task_id] = old
            return False
        c = Coalition(task_id, old.auction_id, leader=min(members, key=robot_sort_key),
                      members=members, costs=dict(old.costs), since=self.now,
                      formed_at=old.formed_at, joined=set(old.joined) & members.keys(),
                      ready=set(old.ready) & members.keys())
        c.state = "executing"
        if not c.complete(self._required(task_id)):
            c.move("short", self.now)
        self.b.ended.discard(old.auction_id)
        self.b.coalitions[old.auction_id] = c
        self.b.version += 1
        self.cls.touch(task_id)
        return True

    def _release_if_abandoned(self, c: Coalition) -> None:
        """No coalition left for a task the world saw started: it is free to plan again,
        unless the world last saw live robots work it that were not in the coalition that
        ended (a coalition we never heard of: a snapshot missed at our start, at 50 robots,
        and a stale leave made us take a box another robot was pushing)."""
        if self.b.live_coalition(c.task) is not None:
            return
        ts = self.b.tasks[c.task]
        others = set(ts.world_robots) - c.left - set(c.members)
        if others & self.b.alive:
            return
        self._unstart(ts)

    def _unstart(self, ts: TaskState) -> None:
        """A task the world saw started that nobody works or holds now: free to plan again."""
        ts.started_at, ts.world_robots = -1.0, ()
        self.b.version += 1

    def _disband(self, c: Coalition, reason: str, announce: bool, detail: str = "") -> None:
        if announce:
            self._emit(Leave(task=c.task, auction_id=c.auction_id, reason=reason,
                             detail=detail))
        if self.me in c.members:
            self._drop_controller(c)
        c.move("disbanded", self.now)
        self.b.version += 1
        if reason in ("disband", "timeout"):
            self._release_if_abandoned(c)
        self.cls.touch(c.task)

    def _resume_controllers(self) -> None:
        """Back from a cut: command the body again for what we are doing, since the world
        may have stopped it meanwhile (to it, our token had vanished as at a death)."""
        for c in self._my_coalitions():
            ctl = self.controllers.get(c.auction_id)
            if ctl is not None and c.auction_id not in self.queued:
                for cmd in ctl.resume(self.body, self.now):
                    self._emit(cmd)

    def _drop_controller(self, c: Coalition) -> None:
        ctl = self.controllers.pop(c.auction_id, None)
        self._commanded.pop(c.auction_id, None)
        if c.auction_id in self.queued:
            self.queued.remove(c.auction_id)
        elif ctl is not None:
            for cmd in ctl.stop(self.body):
                self._emit(cmd)

    def _task_finished(self, task_id: str) -> None:
        self._shadowed.pop(task_id, None)
        for aid in [a for a, ctl in self.controllers.items() if ctl.task.id == task_id]:
            self.controllers.pop(aid, None)
            self._commanded.pop(aid, None)
            if aid in self.queued:
                self.queued.remove(aid)
        if self.round and self.round.task == task_id:
            self._cancel_round()
        if self.pending and self.pending[0] == task_id:
            self.pending = None
        if self.queued and not any(c.state == "executing" for c in self._my_coalitions()
                                   if c.auction_id not in self.queued):
            aid = self.queued.pop(0)
            c = self.b.coalitions.get(aid)
            ctl = self.controllers.get(aid)
            if c is not None and c.live and ctl is not None:
                for cmd in ctl.begin(self.body):
                    self._emit(cmd)
                if ctl.ready:
                    self._announce_ready(c)

    def _my_coalitions(self) -> list[Coalition]:
        key = (self.b.version, self._local)
        if self._mine_key != key:
            self._mine = sorted(self.b.commitments(self.me),
                                key=lambda c: (c.formed_at, c.auction_id))
            self._mine_key = key
        return [c for c in self._mine if c.live and self.me in c.members]

    # ================================================================== decisions
    def _decide(self) -> None:
        self.decisions += 1
        now = self.now
        for aid, ctl in list(self.controllers.items()):
            if ctl.wake_at is not None and now >= ctl.wake_at and aid not in self.queued:
                for cmd in ctl.on_tick(self.body, now):
                    self._emit(cmd)
        if self.round is not None and (now >= self.round.deadline
                                       or self.round.complete(self.b.alive)):
            self._close_round()
        if self.pending is not None and now >= self.pending[2]:
            self.pending = None
        if self._deferred:
            self._answer_deferred()
        self._expire_auctions()
        self._check_stalls()
        self._lead_coalitions()
        if self._ready_said:
            self._repeat_ready()
        if self._listening:
            self._drop_stale_listens()
        if self._free():
            self._select()
            self._park()
        self._status()
        self._request_wakeup(self._free())

    def _free(self) -> bool:
        """In no coalition, round or bid of its own: the robot selects its next task."""
        return not self._my_coalitions() and self.round is None and self.pending is None

    def _empty(self) -> bool:
        """Its battery ran out: the body cannot move, so it takes no task (it cannot even
        reach a charger; docs/world.md)."""
        return self.body.battery <= 0.0 and self.started

    # ================================================================== giving up
    def _check_stalls(self) -> None:
        """Give up the tasks this robot makes no progress on (agent.watchdog)."""
        now = self.now
        mine = [c for c in self._my_coalitions() if c.auction_id not in self.queued]
        self.watch.retain({c.auction_id for c in mine})
        for c in mine:
            ctl = self.controllers.get(c.auction_id)
            if ctl is None:
                continue
            if c.state == "short" or (ctl.phase == "ready" and c.state != "executing"):
                self.watch.waiting(c.auction_id, now)  # on others: not this robot's stall
            elif self.watch.stalled(c.auction_id, ctl.task, now):
                self._give_up(c, ctl)

    def _give_up(self, c: Coalition, ctl: Controller) -> None:
        """Leave the coalition saying why (the world's words where it gave some), take the
        failure penalty for the task, and back away from its object so that whoever takes the
        task next finds room."""
        why = self._stall_reason(c, ctl)
        self._emit(Leave(task=c.task, auction_id=c.auction_id, reason="stalled", detail=why))
        self.b.penalize(c.task, (self.me,))
        self.watch.forget(c.auction_id)
        self._remove_member(c, self.me)
        self._back_away(ctl)

    def _stall_reason(self, c: Coalition, ctl: Controller) -> str:
        idle = self.watch.idle_for(c.auction_id, self.now)
        if self.body.battery <= 0.0:
            why = "battery empty"
        elif self.body.stopped:
            why = "body stopped"
        elif c.task in self._world_note:
            why = self._world_note[c.task]
        else:
            where = "" if ctl.goal is None else \
                f", {distance(self.body.pos, ctl.goal):.1f} m from its goal"
            why = f"{ctl.phase} step {ctl.step}{where}"
        return f"no progress for {idle:.0f} s: {why}"[:256]

    def _back_away(self, ctl: Controller) -> None:
        if self.mission.zero_travel or self._empty():
            return
        x, y = self.body.pos
        ox, oy = ctl.goal or ctl.approach_point(self.body)
        dx, dy = x - ox, y - oy
        n = math.hypot(dx, dy)
        if n < 1e-6:
            dx, dy, n = 1.0, 0.0, 1.0
        a, d = self.mission.arena, self.config.back_off
        r = self.mission.robot_type(self.me).radius
        gx = min(max(x + dx / n * d, r), a.width - r)
        gy = min(max(y + dy / n * d, r), a.height - r)
        self._emit(Command(robot=self.me, kind="goto", x=gx, y=gy))

    def _park(self) -> None:
        """Idle and nothing to do: out of the drop zones still in use (agent.parking)."""
        if not self._free() or self.waiting is not None or self.mission.zero_travel \
                or self.body.moving or self._empty():
            return  # (`_select` may just have taken a task: its commands must stand)
        zones = {s.task.target for s in self.b.tasks.values()
                 if not s.achieved and s.task.target and s.task.type in ("push", "carry")}
        spot = park_spot(self.mission, self.body.pos, self._radius, zones)
        if spot is not None and spot != self._parked:
            self._parked = spot
            self._emit(Command(robot=self.me, kind="goto", x=spot[0], y=spot[1]))

    def _select(self) -> None:
        now = self.now
        if self._empty():
            self.waiting = None
            return
        sel = self.strategy.select(now)
        if sel is None or not self._may_retry(sel.task):
            self.waiting = None
            return
        if self.b.winning_auction(sel.task) is not None or \
                self.b.live_coalition(sel.task) is not None:
            return  # someone leads it already; we answered (or will answer) its call
        if sel.lead:
            self._open(sel.task)
        elif self.waiting is None or self.waiting[0] != sel.task:
            self.waiting = (sel.task, now + self.config.lead_grace)
        elif now >= self.waiting[1]:
            self._open(sel.task)  # the designated lead stayed silent: take the lead

    def _lead_coalitions(self) -> None:
        """As leader: recruit for a short coalition, disband it after the bounded wait, and
        redistribute a task over its time limit (HETERO §4.1)."""
        now = self.now
        for c in list(self._my_coalitions()):
            if c.leader != self.me:
                continue
            task = self.b.tasks[c.task].task
            if c.state == "short":
                if now - c.short_since >= self.config.recruit_timeout:
                    self._disband(c, reason="disband", announce=True)
                elif self.round is None and self._may_retry(c.task):
                    self._open(c.task, recruit_for=c)
            elif (c.state == "executing" and task.time_limit is not None
                  and c.started_at >= 0 and now - c.started_at > task.time_limit):
                self.b.penalize(c.task, c.members)
                self._disband(c, reason="timeout", announce=True)
            elif c.state == "assembling":
                late = [r for r in sorted(c.members, key=robot_sort_key)  # (its own lateness
                        if r != self.me and r not in c.ready  # is its watchdog's business)
                        and now >= self._ready_due(c, r)]
                if late:  # the others wait for them in vain: the team allocates it afresh
                    self._disband(c, reason="disband", announce=True, detail=(
                        f"{', '.join(late)} not ready {now - c.since:.0f} s after the award"))

    def _ready_due(self, c: Coalition, robot: str) -> float:
        """When a member should be ready at the latest: the time it bid to get there (the
        wait for its current task, the drive, the work) with the watchdog's allowance."""
        return c.since + self.config.stall_after + TRAVEL_ALLOWANCE * c.costs.get(robot, 0.0)

    # ================================================================== helpers
    def _conflict_key(self, c: Coalition) -> tuple:
        """Two coalitions for one task: one the world saw working wins (never withdraw robots
        that hold the object), then `coalition_order`."""
        working = set(self.b.tasks[c.task].world_robots)
        return (0 if c.state == "executing" and working & c.members.keys() else 1,
                *coalition_order(c))

    def _roles(self, task_id: str) -> tuple[Role, ...]:
        task = self.b.tasks[task_id].task
        roles = list(task.roles)
        extra = self.b.tasks[task_id].reqno_hint - task.reqno
        if extra > 0:  # the world found the box heavier than planned: more of the first role
            roles[0] = Role(caps=roles[0].caps, count=roles[0].count + extra)
        return tuple(roles)

    def _required(self, task_id: str) -> list[int]:
        return [r.count for r in self._roles(task_id)]

    def _reqno(self, task_id: str) -> int:
        return sum(self._required(task_id))

    def _reclassify_all(self) -> None:
        for t in self.b.tasks:
            self.cls.touch(t)

    def _state(self) -> tuple[str, str, int]:
        mine = self._my_coalitions()
        if mine:
            c = mine[0]
            ctl = self.controllers.get(c.auction_id)
            working = c.state == "executing" and ctl is not None and ctl.phase == "work"
            state = "executing" if working else ("travelling" if ctl and not ctl.ready
                                                 else "forming")
            return state, c.task, c.members.get(self.me, -1)
        if self.round is not None:
            return "auctioning", self.round.task, -1
        if self.pending is not None:
            return "bidding", self.pending[0], -1
        if self.body.stopped:
            return "stopped", "", -1
        return "idle", "", -1

    def _status(self) -> None:
        """The heartbeat every status_period, and a change of state, task or role at most once
        per status_min_gap (changes within the gap go out together at its end)."""
        cfg = self.config
        state, task, role = self._state()
        # Worth telling everyone: being free again, a body that stopped. Taking a task is told
        # by its award and joins, and the steps in between (bidding, forming, travelling,
        # executing) by the coalition's messages and the world's task events; they go out with
        # the heartbeat. (A status on taking too made statuses 22 % of a 30-robot run's traffic.)
        sig = (task, role, state == "stopped")
        old = self._status_sig
        due = cfg.status_period > 0 and self.now >= self._next_status
        changed = cfg.status_on_change and sig != old and (
            old is None or (task == "" and old[0] != "") or sig[2] != old[2])
        if changed and not due and self.now < self._status_at + cfg.status_min_gap - 1e-9:
            self._status_pending = True  # a wake-up at the gap's end sends it
            return
        if not due and not changed:
            return
        self._status_sig, self._status_at, self._status_pending = sig, self.now, False
        if cfg.status_period > 0:
            self._next_status = self.now + cfg.status_period
        self._emit(self.status())

    def status(self) -> Status:
        state, task, role = self._state()
        return Status(robot=self.me, x=self.body.x, y=self.body.y, theta=0.0,
                      battery=max(0.0, self.body.battery), state=state, task=task, role=role,
                      strategy=self.strategy.name,
                      auction_id=self.round.auction_id if self.round else "",
                      achieved=sum(1 for s in self.b.tasks.values() if s.achieved))

    def _request_wakeup(self, selecting: bool) -> None:
        now = self.now
        # The strategy's times (plan starts and ends) matter only to a robot that selects: a
        # committed one hears of its task's end, or any change to its coalition, as an event.
        times = list(self.strategy.wakeups(now)) if self.started and selecting else []
        if self.round is not None:
            times.append(self.round.deadline)
        if self.pending is not None:
            times.append(self.pending[2])
        if self.waiting is not None:
            times.append(self.waiting[1])
        times += [oa.deadline for oa in self._deferred.values()]
        times += [oa.deadline + self.config.award_timeout + 1e-6
                  for per in self.b.auctions.values() for oa in per.values()
                  if oa.auctioneer != self.me]
        times += [ctl.wake_at for ctl in self.controllers.values() if ctl.wake_at is not None]
        times += [self.watch.due(aid, ctl.task) for aid, ctl in self.controllers.items()
                  if aid not in self.queued]
        times += [t + wait for t, wait in self._ready_said.values()]
        if self.config.status_period > 0:
            times.append(self._next_status)
        if self._status_pending:
            times.append(self._status_at + self.config.status_min_gap)
        for t, _ in self.backoff.values():
            times += [t, t + self.config.retry_period]
        for c in self._my_coalitions():
            if c.leader == self.me and c.state == "short":
                times.append(c.short_since + self.config.recruit_timeout)
            if c.leader == self.me and c.state == "assembling":
                times += [self._ready_due(c, r) for r in c.members
                          if r != self.me and r not in c.ready]
            tl = self.b.tasks[c.task].task.time_limit
            if c.leader == self.me and c.state == "executing" and tl is not None:
                times.append(c.started_at + tl + 1e-3)
        future = [t for t in times if t > now + 1e-9]
        if not future:
            return
        at = min(future)
        if at < self._wake_at or self._wake_at <= now:
            self._wake_at = at
            self._out.append(WakeUp(at))

    # ================================================================== snapshots
    def snapshot(self) -> Snapshot:
        """This robot's beliefs, for a restarted peer (`get snapshot/*`)."""
        tasks = []
        for tid, ts in self.b.tasks.items():
            c = self.b.live_coalition(tid)
            state = "achieved" if ts.achieved else (c.state if c else "free")
            coalition = tuple(Member(robot=r, role=role, cost=min(c.costs.get(r, 0.0), 1e8))
                              for r, role in sorted(c.members.items())) if c else ()
            tasks.append(TaskBelief(task=tid, state=state, auction_id=c.auction_id if c else "",
                                    coalition=coalition,
                                    start=max(-1.0, ts.started_at),
                                    end=max(-1.0, ts.achieved_at),
                                    reqno=max(0, ts.reqno_hint)))
        return Snapshot(node=self.me, role="agent", time=max(0.0, self.now), tasks=tuple(tasks),
                        alive=tuple(sorted(self.b.alive)), status=(self.status(),))

    def _back_in(self, node: str, tb: TaskBelief) -> bool:
        """`node`, counted lost while in coalition `tb.auction_id`, is back and its own
        snapshot says it still works that task (its link was cut, not its life): the
        coalition is revived where it had ended, or the member put back where it lives on."""
        if node not in self._lost_from.get(tb.auction_id, ()) or node not in self.b.alive \
                or tb.state not in ("assembling", "executing"):
            return False
        self._lost_from[tb.auction_id].discard(node)
        c = self.b.coalitions.get(tb.auction_id)
        if c is None or not c.live:
            self.b.ended.discard(tb.auction_id)
            return True
        role = next(m.role for m in tb.coalition if m.robot == node)
        c.members[node] = role
        if c.state == "short" and c.complete(self._required(c.task)):
            c.move("assembling", self.now)
        self.b.version += 1
        self.cls.touch(c.task)
        return False  # it lives on, with its member back: nothing to add

    def _merge_snapshot(self, snap: Snapshot) -> None:
        for tb in snap.tasks:
            if tb.task not in self.b.tasks:
                continue
            ts = self.b.tasks[tb.task]
            if tb.state == "achieved":
                if self.b.mark_achieved(tb.task, tb.end if tb.end >= 0 else self.now):
                    self.cls.touch_achieved(tb.task)
                continue
            if tb.start >= 0 and ts.started_at < 0:
                ts.started_at = tb.start
                self.b.version += 1  # (a world fact: plans and their deviations read it)
            members = {m.robot: m.role for m in tb.coalition if m.robot != self.me}
            if not (tb.auction_id and members and snap.role == "agent"):
                continue
            if self.b.known_coalition(tb.auction_id):
                if not self._back_in(snap.node, tb):
                    continue  # a coalition we know ended is not revived from a stale view
                members = {r: ro for r, ro in members.items() if r in self.b.alive}
            held = self.b.live_coalition(tb.task)
            if held is not None and tb.state not in ("assembling", "executing"):
                continue
            state = tb.state if tb.state in ("assembling", "executing", "short") else \
                "assembling"
            c = Coalition(tb.task, tb.auction_id, leader=min(members, key=robot_sort_key),
                          members=members, costs={m.robot: m.cost for m in tb.coalition},
                          formed_at=self.now, since=self.now)
            c.state = state
            if held is not None:
                # Two coalitions took the task while we could not hear each other (a cut): the
                # award-crossing rule decides, as every robot that hears both decides; the
                # loser withdraws (left alone, both went on working the task together).
                if self._conflict_key(c) >= self._conflict_key(held):
                    continue  # ours stands: theirs withdraws when they see it
                self._disband(held, reason="withdrawn", announce=self.me in held.members)
            self.b.coalitions[tb.auction_id] = c
            self.b.version += 1  # the coalition indexes are rebuilt from the version
            self.cls.touch(tb.task)
        for st in snap.status:
            self.b.update_peer(st, self.now)

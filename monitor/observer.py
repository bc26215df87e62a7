"""A silent listener's view of a run: protocol traffic and liveliness in, event records out.

Pure (time is passed in), shared by the monitor process, the live view's reducer
(`monitor.state`) and `muster sim`, so a simulated run and a real one produce the same event log
for the same happenings, and one invariant checker reads both (monitor.invariants).

Every state change goes through a record: the live methods decide which records a message
causes and `_emit` them; `_apply` turns a record into state. So `resume(events)` (a restarted
monitor reading its predecessor's log) rebuilds exactly the state the log describes, and an
old achievement is never logged as new.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from protocol.messages import (Auction, Award, Body, Join, Leave, Status, TaskEvent,
                               WorldState)

from .events import Event, EventLog

POSE_MIN_DIST = 0.25  # m a robot must move before its next `pose` record
POSE_MIN_DT = 0.5  # sim s between two `pose` records of one robot
OBJECT_MIN_TURN = 0.2  # rad a box must turn (or move POSE_MIN_DIST) before its next `object`
DISBANDING = ("disband", "timeout", "withdrawn")  # a leader's leave that ends its coalition


@dataclass
class Coalition:
    """One coalition as the log describes it (keyed by its first auction id)."""

    task: str
    auction_id: str
    leader: str
    members: set[str]
    roles: dict[str, int] = field(default_factory=dict)  # robot -> role index, when known
    ready: set[str] = field(default_factory=set)
    executing: bool = False
    closed: bool = False
    since: float = 0.0  # formed at
    started: float | None = None


@dataclass
class Observer:
    log: EventLog
    robots: tuple[str, ...] = ()
    messages: Counter[str] = field(default_factory=Counter)
    by_task: dict[str, Counter[str]] = field(default_factory=dict)
    coalitions: dict[str, Coalition] = field(default_factory=dict)  # auction id -> coalition
    achieved: dict[str, float] = field(default_factory=dict)
    recovered: set[str] = field(default_factory=set)  # achievements taken from snapshots
    freed: dict[str, float] = field(default_factory=dict)  # task -> time its coalition lost a robot
    alive: set[str] = field(default_factory=set)
    dead: set[str] = field(default_factory=set)
    reallocations: int = 0
    poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # robot -> t, x, y
    world_poses: bool = False  # world/state seen: poses come from the world, not from statuses
    objects: dict[str, tuple[float, float, float, float, str]] = field(
        default_factory=dict)  # box or item -> t, x, y, theta, held_by of its last record
    started: bool = False  # run_start is in the log
    # Leaves that overtook their coalition's award (the network reorders): replayed after it.
    early_leaves: dict[str, list[tuple[str, Leave]]] = field(default_factory=dict)
    # task -> robots the world last said work on it (started, progress, achieved): a world
    # event that overtook the award it followed (another key, another pump) still starts it.
    working: dict[str, frozenset[str]] = field(default_factory=dict)

    # ---------------------------------------------------------------- inputs
    def on_message(self, t: float, sender: str, body: Body) -> None:
        self.messages[body.TYPE] += 1
        task = getattr(body, "task", "")
        if task and not isinstance(body, Status):
            self.by_task.setdefault(task, Counter())[body.TYPE] += 1
        match body:
            case Auction() if not body.cancel:
                self._emit(t, "auction", task=body.task, auction_id=body.auction_id,
                           auctioneer=sender)
            case Award():
                self._award(t, sender, body)
            case Join():
                self._emit(t, "join", task=body.task, auction_id=body.auction_id,
                           robot=sender, ready=body.ready, role=body.role)
            case Leave():
                self._leave(t, sender, body)
            case TaskEvent():
                self._task_event(t, body)
            case Status() if not self.world_poses:
                self._pose(t, body.robot, body.x, body.y, body.battery)
            case WorldState():
                self.world_poses = True
                for r in body.robots:
                    self._pose(t, r.id, r.x, r.y, r.battery)
                for o in body.objects:
                    self._object(t, o.id, o.x, o.y, o.theta, o.held_by)
            case _:
                pass

    def on_liveliness(self, t: float, node: str, alive: bool, **extra: Any) -> None:
        if node not in self.robots:
            return
        if alive:
            if node not in self.alive:
                self._emit(t, "robot_alive", robot=node, **extra)
            return
        if node in self.alive:
            gone = [c for c in self._live() if c.members == {node} and c.executing]
            held = {c.auction_id: c.task for c in self._live() if node in c.members}
            self._emit(t, "robot_dead", robot=node, **extra)
            for c in gone:  # its last member died while working on it
                self._emit(t, "task_interrupted", task=c.task, auction_id=c.auction_id,
                           robots=[node], reason="coalition lost its last member")
            self._reassigned_already(t, held)

    def _reassigned_already(self, t: float, held: dict[str, str]) -> None:
        """Tasks this death freed that another coalition took before we saw the death: the
        robots heard the closed connection before this observer (a busy monitor is served
        last), so the award came first, and no later award would count it."""
        for task in sorted(set(held.values())):
            if task not in self.freed or task in self.achieved:
                continue
            other = next((c for c in self._current(task)
                          if c.members and c.auction_id not in held), None)
            if other is not None:
                self._emit(t, "reassigned", task=task, auction_id=other.auction_id,
                           robots=sorted(other.members), freed_at=self.freed[task])

    def killed(self, t: float, robot: str) -> None:
        """A fault was injected (SIGKILL, sim kill): recorded before its death is observed."""
        self._emit(t, "robot_killed", robot=robot)

    def flush_messages(self, t: float, rejected: dict[str, int] | None = None) -> Event:
        """Log the cumulative message counts (a `messages` record)."""
        return self._emit(t, "messages", counts=dict(sorted(self.messages.items())),
                          by_task={k: dict(sorted(v.items()))
                                   for k, v in sorted(self.by_task.items())},
                          rejected=dict(sorted((rejected or {}).items())))

    def resume(self, events: list[Event]) -> None:
        """Take over a log another observer wrote: its records become this state, unlogged."""
        for rec in events:
            self._apply(rec)

    # ---------------------------------------------------------------- recovery (snapshots)
    def recover_achieved(self, t: float, task: str) -> bool:
        """A snapshot says `task` is achieved: log it unless the log already has it."""
        if task in self.achieved:
            return False
        self._emit(t, "task_achieved", task=task, robots=[], recovered=True)
        self.recovered.add(task)
        return True

    def recover_coalition(self, t: float, task: str, auction_id: str, leader: str,
                          roles: dict[str, int], executing: bool, start: float) -> bool:
        """A snapshot shows a live coalition the log does not know: log its award (and start)."""
        if task in self.achieved or not auction_id or auction_id in self.coalitions:
            return False
        if any(c.task == task for c in self._live()):
            return False
        members = sorted(roles)
        self._emit(t, "award", task=task, auction_id=auction_id, auctioneer=leader,
                   members=members, roles=dict(sorted(roles.items())), recovered=True)
        if executing:
            self._emit(max(0.0, start) if start >= 0 else t, "task_started", task=task,
                       auction_id=auction_id, robots=members, recovered=True)
        return True

    def close_unconfirmed(self, t: float, confirmed: set[str]) -> int:
        """Close the log's live coalitions whose auction id no snapshot confirmed (they ended
        while nobody listened), so a replacement coalition is not taken for a double one."""
        n = 0
        for c in self._live():
            if c.auction_id in confirmed:
                continue
            if c.executing:
                self._emit(t, "task_interrupted", task=c.task, auction_id=c.auction_id,
                           robots=sorted(c.members), reason="not seen after monitor restart",
                           recovered=True)
            c.closed = True
            n += 1
        return n

    # ---------------------------------------------------------------- decisions
    def live(self) -> list[Coalition]:
        return self._live()

    def _live(self) -> list[Coalition]:
        return [c for c in self.coalitions.values() if not c.closed]

    def _current(self, task: str) -> list[Coalition]:
        return [c for c in self._live() if c.task == task]

    def _award(self, t: float, sender: str, aw: Award) -> None:
        members = {m.robot for m in aw.members}
        grown = self.coalitions.get(aw.coalition) if aw.coalition else None
        extra = {"coalition": aw.coalition} if aw.coalition else {}
        self._emit(t, "award", task=aw.task, auction_id=aw.auction_id, auctioneer=sender,
                   members=sorted(members), roles={m.robot: m.role for m in
                                                   sorted(aw.members, key=lambda m: m.robot)},
                   **extra)
        if aw.task in self.freed and aw.task not in self.achieved:
            aid = grown.auction_id if grown is not None else aw.coalition or aw.auction_id
            self._emit(t, "reassigned", task=aw.task, auction_id=aid, robots=sorted(members),
                       freed_at=self.freed[aw.task])
        working = self.working.get(aw.task)
        c = self.coalitions.get(grown.auction_id if grown is not None else aw.auction_id)
        if working and c is not None and not c.executing and not c.closed \
                and c.members & working:
            self._emit(t, "task_started", task=aw.task, auction_id=c.auction_id,
                       robots=sorted(c.members))
        for early_sender, lv in self.early_leaves.pop(aw.coalition or aw.auction_id, []):
            self._leave(t, early_sender, lv)

    def _leave(self, t: float, sender: str, lv: Leave) -> None:
        c = self.coalitions.get(lv.auction_id)
        if c is None and lv.task not in self.achieved:
            self.early_leaves.setdefault(lv.auction_id, []).append((sender, lv))
            return
        self._leave_known(t, sender, lv)

    def _leave_known(self, t: float, sender: str, lv: Leave) -> None:
        c = self.coalitions.get(lv.auction_id)
        if c is None or c.closed:
            return
        # Only a coalition's leader disbands it, but the leadership passes on when the leader
        # dies (to the lowest id left), so a disbanding leave from any member ends it.
        closes = lv.reason in DISBANDING or c.members <= {sender}
        executing = c.executing
        self._emit(t, "leave", task=lv.task, auction_id=lv.auction_id, robot=sender,
                   reason=lv.reason, **({"detail": lv.detail} if lv.detail else {}))
        if lv.reason == "stalled":  # a member gave the task up: it made no progress
            self._emit(t, "task_stalled", task=lv.task, auction_id=lv.auction_id,
                       robot=sender, reason=lv.detail or "no progress")
        if closes and executing:
            why = f"coalition {lv.reason}" if lv.reason in DISBANDING else "coalition empty"
            self._emit(t, "task_interrupted", task=c.task, auction_id=c.auction_id,
                       robots=sorted(c.members), reason=why)

    def _task_event(self, t: float, ev: TaskEvent) -> None:
        working = set(ev.robots)
        if ev.state in ("started", "progress", "achieved"):
            self.working[ev.task] = frozenset(working)
            for c in self._current(ev.task):
                if not c.executing and (c.members & working or not working):
                    self._emit(t, "task_started", task=ev.task, auction_id=c.auction_id,
                               robots=sorted(c.members))
        # A second achievement is recorded too, for the checker to see; but the world's own
        # report of one the log took from a snapshot while the report was on its way (back
        # from a cut) is that same achievement, not a second.
        if ev.state == "achieved":
            if ev.task in self.recovered:
                self.recovered.discard(ev.task)
                return
            self._emit(t, "task_achieved", task=ev.task, robots=sorted(working))

    def _pose(self, t: float, robot: str, x: float, y: float, battery: float) -> None:
        last = self.poses.get(robot)
        if last is not None and (t - last[0] < POSE_MIN_DT
                                 or math.hypot(x - last[1], y - last[2]) < POSE_MIN_DIST):
            return
        self._emit(t, "pose", robot=robot, x=round(x, 3), y=round(y, 3),
                   battery=round(battery, 2))

    def _object(self, t: float, oid: str, x: float, y: float, theta: float,
                held_by: str) -> None:
        """A box's or item's pose, on the same terms as robots' (a box that turns in place
        counts too: a jammed push jiggles and spins it), and whenever it is picked or dropped."""
        last = self.objects.get(oid)
        if last is not None and held_by == last[4]:
            moved = math.hypot(x - last[1], y - last[2]) >= POSE_MIN_DIST
            if t - last[0] < POSE_MIN_DT or not (moved or abs(theta - last[3]) >= OBJECT_MIN_TURN):
                return
        self._emit(t, "object", id=oid, x=round(x, 3), y=round(y, 3), theta=round(theta, 3),
                   held_by=held_by)

    # ---------------------------------------------------------------- records -> state
    def _emit(self, t: float, kind: str, **fields: Any) -> Event:
        rec = self.log.add(t, kind, **fields)
        self._apply(rec)
        return rec

    def _apply(self, rec: Event) -> None:
        kind, t = rec["kind"], rec["t"]
        handler = _APPLY.get(kind)
        if handler is not None:
            handler(self, rec, t)

    def _apply_award(self, rec: Event, t: float) -> None:
        members = set(rec["members"])
        roles = {r: int(i) for r, i in rec.get("roles", {}).items()}
        cid = rec.get("coalition", "")
        grown = self.coalitions.get(cid)
        if grown is not None:  # a leader's recruit round: the same coalition, grown
            if not grown.closed:
                grown.members |= members
                grown.roles.update(roles)
        elif cid:  # a recruit award overtook the original one: it lists every member
            self.coalitions[cid] = Coalition(rec["task"], cid, rec["auctioneer"], members,
                                             roles, since=t)
        elif rec["auction_id"] in self.coalitions:
            return  # a copy of an award already recorded, or one a recruit award overtook
        else:
            self.coalitions[rec["auction_id"]] = Coalition(
                rec["task"], rec["auction_id"], rec["auctioneer"], members, roles, since=t)

    def _apply_join(self, rec: Event, t: float) -> None:
        c = self.coalitions.get(rec["auction_id"])
        if c is not None and not c.closed:
            if "role" in rec:
                c.roles.setdefault(rec["robot"], int(rec["role"]))
            if rec.get("ready"):
                c.ready.add(rec["robot"])

    def _apply_leave(self, rec: Event, t: float) -> None:
        c = self.coalitions.get(rec["auction_id"])
        if c is None or c.closed:
            return
        robot = rec["robot"]
        if rec.get("reason") in DISBANDING:
            c.closed = True
            if c.task not in self.achieved:
                self.freed.setdefault(c.task, t)
            return
        c.members.discard(robot)
        c.ready.discard(robot)
        if not c.members:
            c.closed = True

    def _apply_started(self, rec: Event, t: float) -> None:
        c = self.coalitions.get(rec["auction_id"])
        if c is not None:
            c.executing = True
            if c.started is None:
                c.started = t

    def _apply_interrupted(self, rec: Event, t: float) -> None:
        c = self.coalitions.get(rec["auction_id"])
        if c is not None:
            c.closed = True

    def _apply_achieved(self, rec: Event, t: float) -> None:
        task = rec["task"]
        if task in self.achieved:
            return
        self.achieved[task] = t
        self.freed.pop(task, None)
        for c in self._current(task):
            c.closed = True

    def _apply_alive(self, rec: Event, t: float) -> None:
        self.alive.add(rec["robot"])

    def _apply_dead(self, rec: Event, t: float) -> None:
        node = rec["robot"]
        self.alive.discard(node)
        self.dead.add(node)
        for c in self._live():
            if node in c.members:
                c.members.discard(node)
                c.ready.discard(node)
                if not c.members:
                    c.closed = True
                if c.task not in self.achieved:
                    self.freed.setdefault(c.task, t)

    def _apply_reassigned(self, rec: Event, t: float) -> None:
        self.freed.pop(rec["task"], None)
        self.reallocations += 1

    def _apply_messages(self, rec: Event, t: float) -> None:
        self.messages = Counter(rec.get("counts", {}))
        self.by_task = {k: Counter(v) for k, v in rec.get("by_task", {}).items()}

    def _apply_pose(self, rec: Event, t: float) -> None:
        self.poses[rec["robot"]] = (t, rec["x"], rec["y"])

    def _apply_object(self, rec: Event, t: float) -> None:
        self.objects[rec["id"]] = (t, rec["x"], rec["y"], rec.get("theta", 0.0),
                                   rec.get("held_by", ""))

    def _apply_run_start(self, rec: Event, t: float) -> None:
        self.started = True


_APPLY = {
    "award": Observer._apply_award, "join": Observer._apply_join,
    "leave": Observer._apply_leave, "task_started": Observer._apply_started,
    "task_interrupted": Observer._apply_interrupted, "task_achieved": Observer._apply_achieved,
    "robot_alive": Observer._apply_alive, "robot_dead": Observer._apply_dead,
    "reassigned": Observer._apply_reassigned, "messages": Observer._apply_messages,
    "pose": Observer._apply_pose, "object": Observer._apply_object,
    "run_start": Observer._apply_run_start,
}

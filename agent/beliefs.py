"""A robot's beliefs: tasks' physical states, peers alive and where, auctions and coalitions.

Updated only from events (world task events, peer messages, liveliness), never by guessing;
the classification, the look-ahead and the selection read from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from missions.model import Mission, Point, Task
from protocol.messages import Auction, Status

from .coalition import LIVE_STATES, Coalition, auction_order, robot_sort_key


@dataclass
class TaskState:
    task: Task
    achieved: bool = False
    achieved_at: float = -1.0
    started_at: float = -1.0  # physical start reported by the world (-1: not started)
    world_robots: tuple[str, ...] = ()
    reqno_hint: int = 0  # world's estimate of robots needed (blocked push)
    penalized: set[str] = field(default_factory=set)  # robots that overran its time limit
    # the world's latest report of robots working it (started or progress), and who they were:
    # ALLIANCE's broadcast of another robot's progress (agent.strategies.alliance)
    progress_at: float = -1.0
    progress_by: tuple[str, ...] = ()

    def __setattr__(self, name: str, value: object) -> None:
        if name in _FACTS:
            owner = self.__dict__.get("_owner")
            if owner is not None:  # (None while the dataclass initialises)
                owner._fact_set(self, name, value)
        object.__setattr__(self, name, value)


_FACTS = frozenset(("achieved", "achieved_at", "started_at"))


@dataclass
class OpenAuction:
    task: str
    auction_id: str
    auctioneer: str
    cost: float
    deadline: float
    roles: tuple
    opened_at: float
    basis: float = 0.0  # the world time its auctioneer decided on (Auction.basis)

    @property
    def order(self) -> tuple[float, str]:
        return auction_order(self.cost, self.auctioneer)


@dataclass
class PeerView:
    robot: str
    pos: Point
    # where every robot agrees it is: its start pose, then the end of the last task the world
    # reported it achieving (what plans read, so that robots that heard the same world plan alike)
    anchor: Point = (0.0, 0.0)
    battery: float = 0.0
    state: str = "idle"
    task: str = ""
    last_heard: float = 0.0


class Beliefs:
    """Everything one robot believes; mutated by the core's event handlers."""

    def __init__(self, mission: Mission, me: str):
        self.mission = mission
        self.me = me
        self.tasks: dict[str, TaskState] = {t.id: TaskState(t) for t in mission.tasks}
        for ts in self.tasks.values():
            object.__setattr__(ts, "_owner", self)
        # Per task, how many of its predecessors are not achieved yet, and who waits on each
        # task: `deps_done` reads a count instead of going over the predecessors every time.
        self._undone_deps: dict[str, int] = {t.id: len(set(t.deps)) for t in mission.tasks}
        self._dependents: dict[str, list[str]] = {t.id: [] for t in mission.tasks}
        # Bumped whenever a task's achieved, achieved_at or started_at is set (by whoever sets
        # it): a plan's deviation watch reads only these, the robots alive and the penalties,
        # and `version` (bumped by every coalition message too) would wake it far more often.
        self.facts_version = 0
        self._achieved_key = -1
        self._achieved_ids: tuple[str, ...] = ()
        for t in mission.tasks:
            for d in set(t.deps):
                self._dependents[d].append(t.id)
        self.alive: set[str] = {me}
        self.peers: dict[str, PeerView] = {
            r.id: PeerView(r.id, (r.pose[0], r.pose[1]), anchor=(r.pose[0], r.pose[1]))
            for r in mission.robots}
        self.auctions: dict[str, dict[str, OpenAuction]] = {}  # task -> auction id -> auction
        # where each box and item is now (the world moves them; the mission says where from)
        self.objects: dict[str, Point] = {o.id: o.pos for o in (*mission.boxes, *mission.items)}
        self.coalitions: dict[str, Coalition] = {}  # auction id -> coalition (live ones)
        self.ended: set[str] = set()  # ids of coalitions that are done or disbanded
        self.closed: set[str] = set()  # optional tasks skipped for good (missions.optional)
        self.version = 0  # bumped on every change that can alter a decision
        self.world_time = 0.0  # latest world time stamp seen (task events)
        self.alive_version = 0  # bumped when a robot joins or is lost
        self.penalties = 0  # bumped when a robot is penalised for a task (plans must follow)
        self._index_version = -1
        self._live: dict[str, Coalition] = {}
        self._ordered: list[Coalition] = []
        self._same: tuple[int, ...] = ()  # ids of the coalitions `_ordered` was sorted from
        self._members: dict[str, list[Coalition]] | None = None
        self._busy: frozenset[str] | None = None
        self._short: tuple | None = None
        self._capable: dict[tuple[str, ...], int] = {}
        self._capable_key = -1
        self._free_key: tuple | None = None
        self._free: tuple[str, ...] = ()
        self._alive_order: tuple[str, ...] = ()
        self._alive_order_key = -1

    def _fact_set(self, ts: TaskState, name: str, value: object) -> None:
        """`ts.name` is being set to `value` (TaskState.__setattr__): keep the counts."""
        self.facts_version += 1
        if name == "achieved" and bool(value) != ts.achieved:
            delta = -1 if value else 1
            for t in self._dependents[ts.task.id]:
                self._undone_deps[t] += delta

    # ---------------------------------------------------------------- tasks
    def achieved(self, task_id: str) -> bool:
        return self.tasks[task_id].achieved

    def deps_done(self, task: Task) -> bool:
        return self._undone_deps[task.id] == 0

    def undone_deps(self) -> dict[str, int]:
        """Task -> how many of its predecessors are not achieved yet (read-only)."""
        return self._undone_deps

    def mark_achieved(self, task_id: str, now: float) -> bool:
        ts = self.tasks[task_id]
        if ts.achieved:
            return False
        ts.achieved, ts.achieved_at = True, now
        end = self.mission.task_end(ts.task)
        for r in ts.world_robots:
            if r in self.peers:
                self.peers[r].anchor = end
        for c in self.coalitions_for(task_id):
            c.move("done", now)
        self.auctions.pop(task_id, None)
        self.version += 1
        return True

    def penalize(self, task_id: str, robots) -> None:
        """`robots` failed `task_id` (time limit, or given up stalled): others come first."""
        ts = self.tasks[task_id]
        new = set(robots) - ts.penalized
        if new:
            ts.penalized |= new
            self.penalties += 1
            self.version += 1

    def achieved_ids(self) -> tuple[str, ...]:
        """The achieved tasks' ids, sorted (cached per `facts_version`)."""
        if self._achieved_key != self.facts_version:
            self._achieved_ids = tuple(sorted(t for t, s in self.tasks.items() if s.achieved))
            self._achieved_key = self.facts_version
        return self._achieved_ids

    def remaining(self) -> list[str]:
        return [t for t, s in self.tasks.items() if not s.achieved]

    # ---------------------------------------------------------------- peers
    def peer_joined(self, robot: str) -> bool:
        if robot in self.alive or robot not in self.peers:
            return False
        self.alive.add(robot)
        self.version += 1
        self.alive_version += 1
        return True

    def peer_lost(self, robot: str) -> bool:
        if robot not in self.alive or robot == self.me:
            return False
        self.alive.discard(robot)
        self.version += 1
        self.alive_version += 1
        return True

    def update_peer(self, st: Status, now: float) -> None:
        pv = self.peers.get(st.robot)
        if pv is None:
            return
        pv.pos, pv.battery, pv.state, pv.task, pv.last_heard = (st.x, st.y), st.battery, \
            st.state, st.task, now

    # ---------------------------------------------------------------- auctions
    def add_auction(self, a: Auction, auctioneer: str, now: float) -> OpenAuction:
        oa = OpenAuction(a.task, a.auction_id, auctioneer, a.cost, a.deadline, a.roles, now,
                         a.basis)
        self.auctions.setdefault(a.task, {})[a.auction_id] = oa
        # No version bump: an open auction changes no plan or matching, only who answers it.
        return oa

    def drop_auction(self, task: str, auction_id: str) -> None:
        per = self.auctions.get(task)
        if per and per.pop(auction_id, None) is not None:
            if not per:
                del self.auctions[task]

    def winning_auction(self, task: str) -> OpenAuction | None:
        per = self.auctions.get(task)
        if not per:
            return None
        return min(per.values(), key=lambda a: a.order)

    # ---------------------------------------------------------------- coalitions
    # Every change of a coalition's liveness or membership bumps `version`; the indexes below
    # are rebuilt lazily from it.
    def _reindex(self) -> None:
        if self._index_version == self.version:
            return
        self._index_version = self.version
        dead = [a for a, c in self.coalitions.items() if c.state not in LIVE_STATES]
        if dead:
            self.ended.update(dead)
            # (a new dict, not deletions: a caller may be iterating over the old one)
            self.coalitions = {a: c for a, c in self.coalitions.items() if c.live}
        # Most versions are joins, readiness, members leaving: the same coalitions as at the
        # last rebuild, so the same order and the same coalition per task (their sort keys
        # never change); only the member-based indexes below are rebuilt.
        same = tuple(map(id, self.coalitions.values()))
        if same != self._same:
            self._same = same
            live: dict[str, Coalition] = {}
            self._ordered = sorted(self.coalitions.values(),
                                   key=lambda c: (c.formed_at, c.auction_id))
            for c in self._ordered:
                live.setdefault(c.task, c)
            self._live = live
        self._members = None  # built on first use: most versions never need it
        self._busy = None
        self._short = None

    def _by_member(self) -> dict[str, list[Coalition]]:
        self._reindex()
        if self._members is None:
            members: dict[str, list[Coalition]] = {}
            for c in self._ordered:
                for r in c.members:
                    members.setdefault(r, []).append(c)
            self._members = members
        return self._members

    def known_coalition(self, auction_id: str) -> bool:
        return auction_id in self.coalitions or auction_id in self.ended

    def coalitions_for(self, task_id: str) -> list[Coalition]:
        return [c for c in self.coalitions.values() if c.task == task_id and c.live]

    def live_coalition(self, task_id: str) -> Coalition | None:
        self._reindex()
        c = self._live.get(task_id)
        return c if c is not None and c.live else None

    def commitments(self, robot: str) -> list[Coalition]:
        self._reindex()
        if self._members is None:  # one robot's: a scan is cheaper than the whole index
            return [c for c in self._ordered if c.live and robot in c.members]
        return [c for c in self._members.get(robot, ()) if c.live and robot in c.members]

    def index_commitments(self) -> None:
        """Build the member index now: `commitments` of many robots then reads it."""
        self._by_member()

    def busy_robots(self) -> frozenset[str]:
        self._reindex()
        if self._busy is None:
            busy: set[str] = set()
            for c in self.coalitions.values():
                if c.state in LIVE_STATES:
                    busy.update(c.members)
            self._busy = frozenset(busy)
        return self._busy

    def capable_alive(self, caps: tuple[str, ...]) -> int:
        """How many robots alive have every capability in `caps` (cached per alive set)."""
        if self._capable_key != self.alive_version:
            self._capable, self._capable_key = {}, self.alive_version
        n = self._capable.get(caps)
        if n is None:
            m = self.mission
            n = self._capable[caps] = sum(m.robot_type(r).has_all(caps) for r in self.alive)
        return n

    def live_tasks(self) -> dict[str, Coalition]:
        """Task -> its live coalition (cached per belief version)."""
        self._reindex()
        return self._live

    def short_coalitions(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """(task, members) of the coalitions that fell short, sorted (cached per version)."""
        self._reindex()
        if self._short is None:
            self._short = tuple(sorted((c.task, tuple(sorted(c.members)))
                                       for c in self.coalitions.values() if c.state == "short"))
        return self._short

    def free_robots(self) -> tuple[str, ...]:
        """Alive robots in no live coalition, in robot-id order (cached per belief version)."""
        key = (self.version, self.alive_version)
        if self._free_key != key:
            busy = self.busy_robots()
            if self._alive_order_key != self.alive_version:
                self._alive_order = tuple(sorted(self.alive, key=robot_sort_key))
                self._alive_order_key = self.alive_version
            self._free = tuple(r for r in self._alive_order if r not in busy)
            self._free_key = key
        return self._free

    def in_execution(self, task_id: str) -> bool:
        """'In execution' in the paper's sense: some coalition owns it or an auction is open,
        or the world reports live robots working on it (their coalition's award may never
        have reached us: a link cut)."""
        if self.live_coalition(task_id) is not None or task_id in self.auctions:
            return True
        ts = self.tasks[task_id]
        return ts.started_at >= 0 and not ts.achieved and any(r in self.alive
                                                              for r in ts.world_robots)

"""The monitor's reducer: a mission's live picture from protocol traffic, liveliness and
snapshots (docs/architecture.md §7). Pure: every input carries the wall time it was seen at;
nothing here reads a clock, a socket or a file (the event log it feeds is injected).

    state = MissionState(mission)                    # or MissionState(mission, log=EventLog(...))
    state.on_message(env, wall)                      # every accepted Envelope
    state.on_liveliness(node, alive, wall)
    state.rebuild(snapshots, wall)                   # replies to `get snapshot/*`
    state.tick(wall)                                 # time passes (rates, sim clock)

Coalitions, achievements, deaths and reallocations are tracked by the embedded
`monitor.observer.Observer`, so the live view, the event log and the invariant checker agree on
what happened; the records it emits also make the event feed.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass, field

from missions.model import Mission
from missions.optional import closed_tasks, mission_achieved, mission_over
from protocol.dedup import SeenFilter
from protocol.keys import WORLD_NODE
from protocol.linkcut import LinkCutHolder
from protocol.messages import (Auction, Award, Envelope, Fault, Intent, Snapshot, Status,
                               TaskBelief, TaskEvent, WorldState)
from protocol.order import robot_sort_key
from protocol.worldclock import WorldClock

from .events import Event, EventLog
from .export import as_json, as_snapshot
from .feed import FeedItem, feed_item
from .observer import Coalition, Observer
from .rates import MessageRates

# Display states of a task, in the order the view lists them.
TASK_STATES = ("executing", "forming", "auctioned", "active", "waiting", "achieved")
TASK_STATE_DOC = {
    "executing": "a coalition works on it (the world reports it started)",
    "forming": "a coalition was awarded and is assembling",
    "auctioned": "an auction or intent is open, no coalition yet",
    "active": "every dependency achieved, nobody on it yet (the DAG frontier)",
    "waiting": "some dependency is not achieved yet (waits_on lists them)",
    "achieved": "the world reported it achieved",
}
LIVE_BELIEFS = ("awarded", "assembling", "executing", "short", "forming")  # snapshot states
# wall s the sim clock runs on from the last world/state (sent at most every 0.1 wall s, so
# about 20 missed ones at any speed: protocol.worldclock)
MAX_EXTRAPOLATION = 2.0
REJOIN_SETTLE = 5.0  # wall s after the world's return for the robots' tokens to follow
LOSS_GRACE = 0.3  # wall s a robot loss waits, when nothing else arrives, for the world's to come


@dataclass
class TaskInfo:
    id: str
    type: str
    deps: tuple[str, ...]
    reqno: int
    world: str = "pending"  # the last TaskEvent state (or the world snapshot's)
    progress: float = 0.0
    detail: str = ""
    auction: str = ""  # open auction id, "" when none
    auctioneer: str = ""
    intents: dict[str, float] = field(default_factory=dict)  # robot -> cost
    start: float | None = None
    end: float | None = None
    had_coalition: bool = False


@dataclass
class RobotInfo:
    id: str
    type: str
    capabilities: tuple[str, ...]
    capacity: float
    alive: bool | None = None  # None: not heard of yet
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    battery: float = 0.0
    state: str = ""
    task: str = ""
    role: int = -1
    strategy: str = ""
    last_heard: float | None = None  # wall s of its last status
    stopped: bool = False
    carrying: str = ""
    killed: bool = False


class MissionState:
    """Everything the live view shows, kept up to date by the monitor's inputs.

    Args:
        mission: the mission as run (fleet resized already).
        log: where the observer's records go (the monitor's events.jsonl); None keeps them only
            in the feed.
        feed_size: how many notable events the feed keeps.
        rate_window: wall seconds over which message rates are averaged.
    """

    def __init__(self, mission: Mission, *, log: EventLog | None = None, feed_size: int = 40,
                 rate_window: float = 5.0):
        self.mission = mission
        self._has_optional = any(t.optional for t in mission.tasks)
        self.log = log if log is not None else EventLog(keep=False)
        self.log.listeners.append(self._on_record)
        self.observer = Observer(self.log, tuple(r.id for r in mission.robots))
        self._seen = SeenFilter()
        self.duplicates = 0  # copies of messages already seen, ignored
        self.tasks = {t.id: TaskInfo(t.id, t.type, t.deps, t.reqno) for t in mission.tasks}
        self.robots = {r.id: _robot(mission, r.id) for r in mission.robots}
        self.statuses: dict[str, Status] = {}
        # box / item id -> (x, y, held_by), from world/state (the arena map draws them)
        self.objects: dict[str, tuple[float, float, str]] = {
            **{b.id: (*b.pos, "") for b in mission.boxes},
            **{i.id: (*i.pos, "") for i in mission.items}}
        self.nodes: set[str] = set()  # other live nodes (world, monitor, launcher...)
        self.feed: deque[FeedItem] = deque(maxlen=feed_size)
        self.rejected: dict[str, int] = {}
        self.recovered = 0  # records reconstructed from snapshots
        self.rate_window = rate_window
        self.sim_time = 0.0
        self.wall = 0.0
        self.wall0: float | None = None
        self._clock = WorldClock(max_wall_ahead=MAX_EXTRAPOLATION)  # from world/state
        self._rates = MessageRates(rate_window)
        # Link cuts (protocol.linkcut): a robot loss waits LOSS_GRACE or the next message (the
        # link works: the loss is real) for the world's; held with it, it waits for the world's
        # return however long (counting them after a bound logged a 12 s cut as the team's
        # deaths). A robot the run killed is dead whatever the link does.
        self.cuts = LinkCutHolder(rejoin_settle=REJOIN_SETTLE, grace=LOSS_GRACE,
                                  certain=lambda node: self.robots[node].killed)
        self.resync_due = False  # back from a cut: the owner should `rebuild` from snapshots

    # ================================================================== inputs
    def on_message(self, env: Envelope, wall: float) -> None:
        """One accepted message, seen at `wall` (a copy of one already seen is ignored: the
        log counts each message, and each achievement, once)."""
        if not self._seen.fresh(env):
            self.duplicates += 1
            return
        self._advance(wall)
        self._settle_losses(wall, linked=True)  # (a death before what the peers did about it)
        if env.sender == WORLD_NODE or not self._clock.known:
            self.sim_time = max(self.sim_time, env.sim_time)
        self._rates.count(env.type, wall)
        body = env.body
        match body:
            case Status():
                self._status(body, wall)
            case WorldState():
                self._world_state(body, wall)
            case Intent():
                self._intent(env.sender, body)
            case Auction():
                self._auction(env.sender, body)
            case Award():
                ti = self.tasks.get(body.task)
                if ti is not None:
                    ti.auction, ti.auctioneer = "", ""
                    ti.intents.clear()
            case TaskEvent():
                self._task_event(body)
            case Fault():
                self._note("fault", f"fault {body.kind} on {body.target} (from {env.sender})",
                           "warn")
            case _:
                pass
        self.observer.on_message(self.sim_time, env.sender, body)

    def resume(self, events: list[Event]) -> None:
        """Take over an existing event log (a restarted monitor): the observer's state, task
        times and the feed's tail come from it; nothing is logged again."""
        self.observer.resume(events)
        for rec in events:
            self._on_record(rec)
            self.sim_time = max(self.sim_time, rec["t"])
            robot = self.robots.get(rec.get("robot", ""))
            if robot is not None and rec["kind"] in ("robot_killed", "robot_alive"):
                robot.killed = rec["kind"] == "robot_killed"
        for rid, robot in self.robots.items():
            if rid in self.observer.alive:
                robot.alive = True
            elif rid in self.observer.dead:
                robot.alive = False

    def on_liveliness(self, node: str, alive: bool, wall: float, **extra: object) -> None:
        """A liveliness token appeared (alive) or vanished. A robot's loss is committed at the
        next message or after LOSS_GRACE, unless the world's token vanishes meanwhile: then it
        waits for the world (`cuts`)."""
        self._advance(wall)
        robot = self.robots.get(node)
        if robot is None:
            if node == WORLD_NODE:
                self._world_liveliness(alive, wall)
            (self.nodes.add if alive else self.nodes.discard)(node)
            return
        if not alive:
            # (a robot this run killed is dead whatever the link did: held through a cut of
            # our own link at the same moment, two kills were never logged in a short run)
            self.cuts.lost(node, wall, extra)
            return
        if self.cuts.returned(node):
            return  # back from a cut, or a flap within one burst: it never died
        robot.killed = False  # (revived)
        self._set_alive(node, True, extra)

    def _world_liveliness(self, alive: bool, wall: float) -> None:
        was = WORLD_NODE in self.nodes
        self._note("node", f"world {'up' if alive else 'gone'}", None if alive else "death")
        if not alive and was:
            self.cuts.world_lost(wall)
        elif alive and self.cuts.world_back(wall):
            self.resync_due = True  # what was published meanwhile never reached us

    def _set_alive(self, node: str, alive: bool, extra: dict[str, object]) -> None:
        self.robots[node].alive = alive
        self.observer.on_liveliness(self.sim_time, node, alive, **extra)

    def _settle_losses(self, wall: float, linked: bool = False) -> None:
        """Commit the pending losses once a message shows our link works (`linked`) or their
        grace is over, and the held ones once the cut is over."""
        for node, extra in self.cuts.settle(wall, linked=linked):
            self._set_alive(node, False, extra)

    def killed(self, robot: str, wall: float) -> None:
        """A fault injected by whoever runs the mission (launcher, `muster kill`)."""
        self._advance(wall)
        if robot in self.robots:
            self.robots[robot].killed = True
        self.observer.killed(self.sim_time, robot)

    def rebuild(self, snapshots: list[Snapshot], wall: float, *, restart: bool = False) -> int:
        """Seed the picture from `get snapshot/*` replies (world first: it is the authority on
        achievement). With `restart` (a monitor taking over a log), coalitions the log shows
        live that no agent confirms are closed. Returns the number of records recovered."""
        self._advance(wall)
        before = self.recovered
        worlds = [s for s in snapshots if s.role == "world"]
        others = sorted((s for s in snapshots if s.role != "world"), key=lambda s: s.node)
        for snap in worlds:  # achievements first: they close their coalitions
            self.on_snapshot(snap, wall)
        if restart and any(s.role == "agent" for s in others):
            # Then close what nobody confirms, so a replacement coalition can be recovered.
            confirmed = {tb.auction_id for s in others for tb in s.tasks
                         if tb.state in LIVE_BELIEFS and tb.auction_id}
            self.observer.close_unconfirmed(self.sim_time, confirmed)
        for snap in others:
            self.on_snapshot(snap, wall)
        return self.recovered - before

    def on_snapshot(self, snap: Snapshot, wall: float) -> set[str]:
        """One snapshot; returns the auction ids of the live coalitions it shows."""
        self._advance(wall)
        if snap.role == "world":
            self.sim_time = max(self.sim_time, snap.time)
        for st in snap.status:
            if st.robot in self.robots:
                self._status(st, wall)
        for node in snap.alive:
            robot = self.robots.get(node)
            if robot is not None and robot.alive is None:
                robot.alive = True
        live: set[str] = set()
        for tb in snap.tasks:
            if tb.task in self.tasks and self._belief(snap, tb):
                live.add(tb.auction_id)
        return live

    def reconcile_alive(self, nodes: set[str], wall: float) -> None:
        """The nodes alive now (asked of the network): robots the log believed alive that are
        gone died while nobody listened. Not while the world is missing from the answer (or
        gone): that is our own link, most likely, and liveliness will tell. Nor while losses
        held through a cut settle: the world's token is back, the robots' follow one by one
        over seconds, and the answer of that moment misses them (the holder counts those
        that do not come back)."""
        self._advance(wall)
        if self.cuts.cut or self.cuts.settling \
                or (WORLD_NODE in self.nodes and WORLD_NODE not in nodes):
            return
        for robot in sorted(self.observer.alive - nodes):
            self.on_liveliness(robot, False, wall, recovered=True)
        for node in sorted(nodes):
            if node in self.robots and node not in self.observer.alive:
                self.on_liveliness(node, True, wall)
            elif node not in self.robots:
                self.nodes.add(node)
        self._settle_losses(wall, linked=True)  # one whole answer (with the world in it)

    def set_rejected(self, counts: dict[str, int]) -> None:
        """Messages the receiving bus dropped, by reason (protocol.inbound.REASONS)."""
        self.rejected = dict(counts)

    def tick(self, wall: float) -> None:
        """Time passes without input: rates decay, the sim clock runs on, losses settle."""
        self._advance(wall)
        self._settle_losses(wall)

    # ================================================================== queries
    def task_state(self, task_id: str) -> str:
        ti = self.tasks[task_id]
        if task_id in self.observer.achieved or ti.world == "achieved":
            return "achieved"
        live = self.coalitions_of(task_id)
        if any(c.executing for c in live) and ti.world != "interrupted":
            return "executing"
        if not ti.had_coalition and ti.world in ("started", "progress", "blocked"):
            return "executing"
        if live:
            return "forming"
        if ti.auction or ti.intents:
            return "auctioned"
        return "waiting" if self.waits_on(task_id) else "active"

    def task_states(self) -> dict[str, str]:
        """Every task's display state (one pass; the view asks once per frame)."""
        return {tid: self.task_state(tid) for tid in self.tasks}

    def waits_on(self, task_id: str) -> tuple[str, ...]:
        """The task's dependencies not achieved yet."""
        return tuple(d for d in self.tasks[task_id].deps if self.task_state(d) != "achieved")

    def coalitions_of(self, task_id: str) -> list[Coalition]:
        return [c for c in self.observer.live() if c.task == task_id]

    @property
    def coalitions(self) -> list[Coalition]:
        """Live coalitions, forming and working, oldest first (a late award for an achieved
        task makes a coalition in the log, which the view does not show)."""
        return sorted((c for c in self.observer.live() if c.task not in self.observer.achieved),
                      key=lambda c: (c.since, c.auction_id))

    @property
    def speed(self) -> float | None:
        """The world's sim seconds per wall second, once a world/state was seen."""
        return self._clock.speed if self._clock.known else None

    @property
    def achieved(self) -> int:
        return sum(1 for t in self.tasks if self.task_state(t) == "achieved")

    def mission_over(self) -> bool:
        """Every mandatory task achieved and every optional one achieved or closed for good
        (missions.optional: its window passed, its game began)."""
        done = {t for t in self.tasks if self.task_state(t) == "achieved"}
        if len(done) == len(self.tasks) or not self._has_optional:
            return len(done) == len(self.tasks)
        started = {t for t, ti in self.tasks.items() if ti.start is not None}
        return mission_over(self.mission, done,
                            closed_tasks(self.mission, self.sim_time, done, started))

    def mission_achieved(self) -> bool:
        """Every mandatory task achieved (optional ones may be skipped)."""
        return mission_achieved(self.mission, {t for t in self.tasks
                                               if self.task_state(t) == "achieved"})

    @property
    def messages(self) -> Counter[str]:
        return self.observer.messages

    def rates(self) -> dict[str, float]:
        """Messages per wall second by type, over the last `rate_window` seconds."""
        return {} if self.wall0 is None else self._rates.per_second(self.wall, self.wall0)

    def to_snapshot(self, node: str = "monitor") -> Snapshot:
        """This picture as a `Snapshot` (what `snapshot/monitor` answers)."""
        return as_snapshot(self, node)

    def to_json(self) -> dict:
        """The picture as plain data (`muster status --json`)."""
        return as_json(self)

    # ================================================================== internals
    def _advance(self, wall: float) -> None:
        if self.wall0 is None:
            self.wall0 = wall
        self.wall = max(self.wall, wall)
        if self._clock.known:
            self.sim_time = max(self.sim_time, self._clock.now(self.wall))
        self._rates.forget(self.wall)

    def _status(self, st: Status, wall: float) -> None:
        robot = self.robots.get(st.robot)
        if robot is None:
            return
        self.statuses[st.robot] = st
        if not self._clock.known:
            robot.x, robot.y, robot.theta, robot.battery = st.x, st.y, st.theta, st.battery
        robot.state, robot.task, robot.role, robot.strategy = st.state, st.task, st.role, \
            st.strategy
        robot.last_heard = wall

    def _world_state(self, ws: WorldState, wall: float) -> None:
        self._clock.observe(ws.time, ws.speed, wall)
        self.sim_time = max(self.sim_time, ws.time)
        for rs in ws.robots:
            robot = self.robots.get(rs.id)
            if robot is not None:
                robot.x, robot.y, robot.theta, robot.battery = rs.x, rs.y, rs.theta, rs.battery
                robot.stopped, robot.carrying = rs.stopped, rs.carrying
        for ob in ws.objects:
            self.objects[ob.id] = (ob.x, ob.y, ob.held_by)

    def _intent(self, sender: str, it: Intent) -> None:
        ti = self.tasks.get(it.task)
        if ti is not None:
            if it.withdraw:
                ti.intents.pop(sender, None)
            else:
                ti.intents[sender] = it.cost

    def _auction(self, sender: str, au: Auction) -> None:
        ti = self.tasks.get(au.task)
        if ti is None:
            return
        if not au.cancel:
            ti.auction, ti.auctioneer = au.auction_id, sender
        elif ti.auction == au.auction_id:
            ti.auction, ti.auctioneer = "", ""

    def _task_event(self, ev: TaskEvent) -> None:
        ti = self.tasks.get(ev.task)
        if ti is None:
            return
        ti.world, ti.progress = ev.state, ev.progress
        if ev.state == "started" and ti.start is None:
            ti.start = self.sim_time
        if ev.state == "blocked":
            ti.detail = ev.detail or "blocked"
            self._note("blocked", f"{ev.task} blocked: {ti.detail}"
                       + (f" (needs {ev.reqno} robots)" if ev.reqno else ""), "warn")
        if ev.reqno and ev.reqno != ti.reqno:
            ti.reqno = ev.reqno

    def _belief(self, snap: Snapshot, tb: TaskBelief) -> bool:
        """Apply one task belief of a snapshot; True when it shows a live coalition."""
        ti = self.tasks[tb.task]
        obs = self.observer
        if snap.role == "world":
            ti.world = tb.state
            if tb.start >= 0 and ti.start is None:
                ti.start = tb.start
            if tb.reqno:
                ti.reqno = tb.reqno
        if tb.state == "achieved":
            end = tb.end if tb.end >= 0 else self.sim_time
            obs.recover_achieved(end, tb.task)
            return False
        if snap.role == "world" or tb.state not in LIVE_BELIEFS or not tb.coalition:
            return False
        roles = {m.robot: m.role for m in tb.coalition}
        obs.recover_coalition(self.sim_time, tb.task, tb.auction_id,
                              _leader(tb.task, tb.auction_id, roles), roles,
                              executing=tb.state == "executing", start=tb.start)
        return True

    def _on_record(self, rec: Event) -> None:
        kind = rec["kind"]
        if rec.get("recovered"):
            self.recovered += 1
        if kind in ("award", "task_started"):
            ti = self.tasks.get(rec["task"])
            if ti is not None:
                ti.had_coalition = True
                if kind == "task_started" and ti.start is None:
                    ti.start = rec["t"]
        elif kind == "task_achieved":
            ti = self.tasks.get(rec["task"])
            if ti is not None and ti.end is None:
                ti.end = rec["t"]
        item = feed_item(rec)
        if item is not None:
            self.feed.append(item)

    def remark(self, text: str, flag: str | None = None) -> None:
        """A line from whoever runs the view (the launcher's notes) into the event feed."""
        self._note("remark", text, flag)

    def _note(self, kind: str, text: str, flag: str | None) -> None:
        self.feed.append(FeedItem(round(self.sim_time, 3), kind, text, flag))


def _robot(mission: Mission, robot_id: str) -> RobotInfo:
    r = mission.robot_by_id[robot_id]
    rt = mission.robot_types[r.type]
    return RobotInfo(robot_id, r.type, tuple(sorted(rt.cap_set)), rt.battery.capacity,
                     x=r.pose[0], y=r.pose[1], theta=r.pose[2], battery=rt.battery.capacity)


def _leader(task: str, auction_id: str, roles: dict[str, int]) -> str:
    """The auctioneer named in an auction id (agents make them `<task>.<robot>.<n>`), else the
    lowest member id in the agents' order (protocol.order), as agents themselves assume
    (agent.core._merge_snapshot)."""
    rest = auction_id[len(task) + 1:] if auction_id.startswith(task + ".") else ""
    robot = rest.rsplit(".", 1)[0] if "." in rest else ""
    return robot if robot in roles else min(roles, key=robot_sort_key)

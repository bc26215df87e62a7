"""`muster sim`: a deterministic discrete-event simulation of a whole team in one process.

N decision cores talk through the in-memory bus (seeded latency, loss, duplication, reordering);
a kinematic world (muster.sim.kinematic) plays the world; a silent observer writes the same event
log a real run's monitor writes. Time jumps from event to event; one seed gives one run.
"""

from __future__ import annotations

import gc
import heapq
import itertools
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from agent.core import DecisionCore
from agent.events import Action, Listen, PeerJoined, PeerLost, PeerMessage, Publish, Start, \
    Tick, WakeUp, WorldObjects, WorldTask
from agent.strategy import CoreConfig, Strategy
from missions.model import Mission
from missions.optional import closed_tasks, mission_achieved, mission_over
from monitor.events import EventLog
from monitor.observer import Observer
from monitor.summary import summarize
from protocol.keys import WORLD_NODE
from protocol.dedup import SeenFilter
from protocol.memory_bus import MemoryNetwork
from protocol.messages import Command, Envelope, TaskEvent

from .kinematic import KinematicWorld

OBSERVER_NODE = "observer"
MAX_TURNS_PER_INSTANT = 10_000  # a bug detector: real exchanges settle in a few turns
SETTLE = 1.0  # sim s after the end during which messages in flight are still delivered


GC_GEN0_THRESHOLD = 50_000


@contextmanager
def _fewer_collections() -> Iterator[None]:
    """A run allocates millions of short-lived, acyclic objects (events, messages, tuples) that
    reference counting frees; at the default threshold (700 allocations) the cyclic collector
    keeps traversing the growing event log and caches for nothing, about a sixth of the run's
    time. Collect less often during the run; restore the previous thresholds after."""
    before = gc.get_threshold()
    gc.set_threshold(GC_GEN0_THRESHOLD, *before[1:])
    try:
        yield
    finally:
        gc.set_threshold(*before)


class Livelock(RuntimeError):
    """The cores exchanged messages endlessly at one instant (a protocol bug)."""


@dataclass(frozen=True)
class SimOptions:
    strategy: str = "dptss"
    seed: int = 0
    latency: float | tuple[float, float] = 0.0
    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    duration_noise: float = 0.0
    travel_noise: float = 0.0  # each robot drives at speed x U(1-x, 1+x), unknown to it
    kills: tuple[tuple[str, float], ...] = ()  # (robot, sim time)
    max_time: float = 1e6  # sim seconds; the run stops unachieved past this
    config: CoreConfig = field(default_factory=CoreConfig)
    strategy_options: object = None  # the strategy's options object (None: its defaults)


@dataclass
class SimResult:
    mission: str
    strategy: str
    robots: int
    seed: int
    achieved: bool
    makespan: float
    wall_seconds: float
    tasks: list[dict]
    messages: dict[str, int]
    messages_total: int
    killed: list[dict]
    reallocations: int
    deaths: list[dict]
    link_cuts: list[dict]
    events: list[dict]
    decisions: int
    path_length: dict[str, float]
    reason: str = ""  # why a run ended unachieved ("" when achieved)

    def summary(self) -> dict:
        d = {k: v for k, v in self.__dict__.items() if k != "events"}
        d["makespan"] = round(self.makespan, 6) if self.achieved else None
        d["wall_seconds"] = round(self.wall_seconds, 4)
        return d


class Simulation:
    def __init__(self, mission: Mission, options: SimOptions | None = None,
                 event_log: str | Path | None = None):
        self.m = mission
        self.o = options or SimOptions()
        o = self.o
        self.net = MemoryNetwork(seed=o.seed, latency=o.latency, loss=o.loss,
                                 duplicate=o.duplicate, reorder=o.reorder)
        self.world = KinematicWorld(mission, seed=o.seed, duration_noise=o.duration_noise,
                                    travel_noise=o.travel_noise)
        self.log = EventLog(event_log)
        robot_ids = tuple(r.id for r in mission.robots)
        self.observer = Observer(self.log, robot_ids)
        self.cores: dict[str, DecisionCore] = {}
        self.buses = {}
        self._timers: list[tuple[float, int, str]] = []
        self._task_subs: dict[str, dict[tuple[str, str], object]] = {}
        self._pending: dict[str, list] = {}
        self._seen = SeenFilter()
        self.core_seconds = 0.0  # wall time spent inside the decision cores
        self.world_seconds = 0.0  # ... and inside the simulated world (bench core)
        self._dead_decisions = 0
        self.core_events = 0
        self._last_cmd: dict[str, tuple[float, int]] = {}
        self._seq = itertools.count()
        self._kills = sorted(((t, r) for r, t in o.kills), key=lambda x: (x[0], x[1]))
        self.killed: list[dict] = []
        self._achieved_at: dict[str, float] = {}
        self._started: set[str] = set()
        self._closed: set[str] = set()
        self._optional = any(t.optional for t in mission.tasks)
        self._undone_cores: list[DecisionCore] | None = None  # cores whose strategy may give up
        self._setup(robot_ids)

    # ------------------------------------------------------------------ wiring
    def _setup(self, robot_ids: tuple[str, ...]) -> None:
        m, net = self.m, self.net
        self.world_bus = net.bus(WORLD_NODE, m.id)
        self.world_bus.subscribe(self.world_bus.keys.family_all("cmd"), self._on_command)
        self.world_bus.declare_token()
        self.obs_bus = net.bus(OBSERVER_NODE, m.id)
        self.obs_bus.subscribe(self.obs_bus.keys.all(), self._on_observed)
        self.obs_bus.watch_liveliness(
            lambda node, alive: self.observer.on_liveliness(self.net.now, node, alive))
        for r in robot_ids:
            core = DecisionCore(m, r, self.o.strategy, self.o.config,
                                options=self.o.strategy_options, seed=self.o.seed)
            self.cores[r] = core
            bus = net.bus(r, m.id)
            self.buses[r] = bus
            for keyexpr in bus.keys.robot_keyexprs(core.message_strategy):
                bus.subscribe(keyexpr, self._peer_handler(r))
            bus.watch_liveliness(self._liveliness_handler(r))
            bus.declare_token()
        self.log.add(0.0, "run_start", mission=m.id, strategy=self.o.strategy,
                     robots=list(robot_ids), seed=self.o.seed)

    def _peer_handler(self, robot: str):
        def handle(key: str, env: Envelope) -> None:
            if robot not in self.cores or env.sender == robot:
                return
            now = self.net.now
            if isinstance(env.body, TaskEvent):
                self._queue(robot, WorldTask(now, env.body, env.sim_time))
            else:
                self._queue(robot, PeerMessage(now, env.sender, env.body))
        return handle

    def _liveliness_handler(self, robot: str):
        def handle(node: str, alive: bool) -> None:
            if robot not in self.cores or node == robot or node not in self.m.robot_by_id:
                return
            ev = PeerJoined(self.net.now, node) if alive else PeerLost(self.net.now, node)
            self._queue(robot, ev)
        return handle

    def _queue(self, robot: str, ev) -> None:
        """Events for one core within one instant are fed together (one decision per turn, as
        a real agent's loop drains its queue before deciding)."""
        self._pending.setdefault(robot, []).append(ev)

    def _feed(self) -> int:
        n = 0
        while self._pending:
            batch, self._pending = self._pending, {}
            for robot, events in batch.items():
                core = self.cores.get(robot)
                if core is not None:
                    t0 = time.perf_counter()
                    actions = core.handle_many(events)
                    self.core_seconds += time.perf_counter() - t0
                    self.core_events += len(events)
                    self._act(robot, actions)
                    n += len(events)
        return n

    def _on_command(self, key: str, env: Envelope) -> None:
        # As the world process does: a late or duplicated older command never undoes a newer.
        order = (env.sim_time, env.seq)
        if isinstance(env.body, Command) and order > self._last_cmd.get(env.sender, (-1.0, -1)):
            self._last_cmd[env.sender] = order
            t0 = time.perf_counter()
            self.world.apply(env.body)
            self.world_seconds += time.perf_counter() - t0

    def _on_observed(self, key: str, env: Envelope) -> None:
        if self._seen.fresh(env):  # the network may duplicate: log each message once
            self.observer.on_message(self.net.now, env.sender, env.body)

    def _act(self, robot: str, actions: list[Action]) -> None:
        bus = self.buses[robot]
        now = self.net.now
        for a in actions:
            if isinstance(a, Publish):
                bus.publish(a.body, sim_time=now)
            elif isinstance(a, WakeUp):
                heapq.heappush(self._timers, (a.at, next(self._seq), robot))
            elif isinstance(a, Listen):
                self._listen(robot, a)

    def _listen(self, robot: str, a: Listen) -> None:
        subs = self._task_subs.setdefault(robot, {})
        k = (a.family, a.task)
        if a.on and k not in subs:
            bus = self.buses[robot]
            keyexpr = bus.keys.bids(a.task) if a.family == "bid" else bus.keys.joins(a.task)
            subs[k] = bus.subscribe(keyexpr, self._peer_handler(robot))
        elif not a.on and k in subs:
            subs.pop(k).undeclare()

    # ------------------------------------------------------------------ main loop
    def run(self, each_step: Callable[["Simulation"], None] | None = None) -> SimResult:
        """Start, step until done, finish; `each_step` (progress reports) runs after every step."""
        with _fewer_collections():
            self.start()
            while self.step():
                if each_step is not None:
                    each_step(self)
            return self.finish()

    def start(self) -> None:
        """Everyone's liveliness, then every core's Start (a run is start, steps, finish)."""
        self._wall0 = time.perf_counter()
        self._pump()  # liveliness of everybody, before anyone decides
        for r, core in self.cores.items():
            self._act(r, core.handle(Start(0.0)))

    def step(self) -> bool:
        """Advance to the next instant something happens and run it; False when the mission
        is achieved, nothing is left to happen, or the time limit is reached."""
        if len(self._achieved_at) == len(self.m.tasks) or self._over():
            return False
        if self._given_up() is not None:
            return False
        t = self._next_time()
        if t is None or t > self.o.max_time:
            return False
        self._step(t)
        return True

    def _over(self) -> bool:
        """With optional tasks: every mandatory task achieved and every optional one achieved
        or closed (missions.optional), so nothing is left that could still happen."""
        if not self._optional:
            return False
        self._closed = closed_tasks(self.m, self.net.now, self._achieved_at, self._started,
                                    self._closed)
        return mission_over(self.m, self._achieved_at, self._closed)

    def _given_up(self) -> str | None:
        """Why the run can no longer be achieved, once every task underway is over: a live
        robot's strategy will never pursue some task again (`Strategy.undone`); else None."""
        if self._undone_cores is None:
            self._undone_cores = [c for c in self.cores.values()
                                  if type(c.strategy).undone is not Strategy.undone]
        live = [c for c in self._undone_cores if c.me in self.cores]  # (killed: removed)
        if not live or any(c.my_coalitions() for c in self.cores.values()):
            return None
        for c in live:
            undone = c.strategy.undone()
            if undone:
                return "; ".join(f"{t}: {why}" for t, why in undone)
        return None

    def kill_now(self, robot: str) -> None:
        """Kill `robot` at the current instant (as --kill does at its time)."""
        self._kills.insert(0, (self.net.now, robot))
        self._fire_kills(self.net.now)
        self._pump()

    def finish(self) -> SimResult:
        # Let what is still in flight land (the last achievement reaching the observer), so
        # the event log tells the whole story; nothing new starts.
        settle_until = self.net.now + SETTLE
        while (t := self.net.next_delivery_time()) is not None and t <= settle_until:
            self._step(t)
        makespan = max(self._achieved_at.values(), default=0.0)
        achieved = mission_achieved(self.m, self._achieved_at)
        self.observer.flush_messages(self.net.now)
        reason = "achieved" if achieved else (self._given_up() or "stalled or timed out")
        self.log.add(self.net.now, "run_end", achieved=achieved,
                     makespan=round(makespan, 6) if achieved else None, reason=reason)
        self.log.close()
        result = self._result(achieved, makespan, time.perf_counter() - self._wall0)
        result.reason = "" if achieved else reason
        return result

    def _step(self, t: float) -> None:
        self.net.deliver_due(t)
        t0 = time.perf_counter()
        self.world.advance(t)
        self.world_seconds += time.perf_counter() - t0
        self._fire_kills(t)
        self._fire_timers(t)
        self._pump()

    def _next_time(self) -> float | None:
        cands = [self.net.next_delivery_time(), self.world.next_time()]
        if self._timers:
            cands.append(self._timers[0][0])
        if self._kills:
            cands.append(self._kills[0][0])
        live = [c for c in cands if c is not None]
        return max(min(live), self.net.now) if live else None

    def _pump(self) -> None:
        """Run every handler due now, and what they cause at the same instant."""
        turns = 0
        while True:
            turns += 1
            if turns > MAX_TURNS_PER_INSTANT:
                raise Livelock(f"{turns} message turns at sim time {self.net.now:.6f} without "
                               "time moving: the cores keep answering each other")
            self.net.deliver_due()
            n = self.world_bus.poll()
            self._publish_world()
            self.net.deliver_due()
            for bus in self.buses.values():
                if bus.pending:
                    n += bus.poll()
            n += self._feed()
            n += self.obs_bus.poll()
            n += self._publish_world()
            n += self._feed()
            if n == 0 and self.net.next_delivery_time() != self.net.now:
                break

    def _publish_world(self) -> int:
        t0 = time.perf_counter()
        events, updates = self.world.drain()
        objects = tuple(self.world.drain_objects())
        self.world_seconds += time.perf_counter() - t0
        now = self.net.now
        for ev in events:
            if ev.state == "achieved" and ev.task not in self._achieved_at:
                self._achieved_at[ev.task] = now
            elif ev.state == "started":
                self._started.add(ev.task)
            self.world_bus.publish(ev, sim_time=now)
        for robot, up in updates:
            if robot in self.cores:
                self._queue(robot, up)
        if objects:  # as the world's state telemetry would show them
            for robot in self.cores:
                self._queue(robot, WorldObjects(now, objects))
        return len(events) + len(updates)

    def _fire_timers(self, t: float) -> None:
        while self._timers and self._timers[0][0] <= t + 1e-12:
            _, _, robot = heapq.heappop(self._timers)
            core = self.cores.get(robot)
            if core is not None:
                t0 = time.perf_counter()
                actions = core.handle(Tick(t))
                self.core_seconds += time.perf_counter() - t0
                self.core_events += 1
                self._act(robot, actions)

    def _fire_kills(self, t: float) -> None:
        while self._kills and self._kills[0][0] <= t + 1e-12:
            _, robot = self._kills.pop(0)
            if robot not in self.cores:
                continue
            self.observer.killed(t, robot)
            self.killed.append({"robot": robot, "at": t})
            self._dead_decisions += self.cores[robot].decisions
            del self.cores[robot]
            self.net.kill(robot)
            self.world.kill(robot)

    # ------------------------------------------------------------------ results
    def _result(self, achieved: bool, makespan: float, wall: float) -> SimResult:
        # One summary for sim and real runs (monitor.summary), from the event log; the engine
        # adds what only it knows: the wall time it measured, decisions, exact path lengths.
        s = summarize(self.log.events, self.m)
        s.update(achieved=achieved, makespan=makespan, wall_seconds=wall)
        return SimResult(**s, events=self.log.events,
                         decisions=self._dead_decisions + sum(c.decisions
                                                              for c in self.cores.values()),
                         path_length={r: round(d, 3) for r, d in self.world.distance.items()})


def simulate(mission: Mission, options: SimOptions | None = None,
             event_log: str | Path | None = None) -> SimResult:
    with _fewer_collections():  # (setting up a big team allocates as much as a run)
        return Simulation(mission, options, event_log).run()

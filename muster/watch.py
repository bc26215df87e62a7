"""The launcher's own view of a run, from its own bus (node "launcher").

The launcher must know, without the monitor (which may be dead): who is alive (readiness,
deaths and their detection time), the world's clock (to apply `--kill ROBOT@SECONDS` at sim
times), which tasks the world achieved (completion) and which awards went out (reassignment
after a kill). It also runs the monitor's pure observer (monitor.observer) over what it hears,
so a summary can be made even when the monitor's event log is missing, and it hands every
message to optional listeners (the live view's reducer).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from agent.clock import WorldClock
from missions.model import Mission
from missions.optional import closed_tasks, mission_over
from monitor.events import EventLog
from monitor.observer import Observer
from protocol.bus import Bus
from protocol.dedup import SeenFilter
from protocol.keys import WORLD_NODE
from protocol.messages import Award, Envelope, Leave, Snapshot, Status, TaskEvent, WorldState

log = logging.getLogger("muster.up")

PROGRESS_STEP = 0.02  # a rise of a task's progress that counts as the run moving on

# Every protocol family but world/state (telemetry, heard separately, latest only).
FAMILIES = ("status", "intent", "auction", "bid", "award", "join", "leave", "task", "cmd",
            "fault")

MessageListener = Callable[[float, str, Envelope], None]  # (sim time, key, envelope)
LivenessListener = Callable[[float, str, bool], None]  # (sim time, node, alive)


@dataclass
class AwardSeen:
    wall: float
    t: float
    task: str
    auction_id: str
    members: tuple[str, ...]


@dataclass
class RunWatch:
    """What the launcher knows of the run; fed by `poll()` on the launcher's loop."""

    bus: Bus
    mission: Mission
    wall: Callable[[], float] = time.time
    clock: WorldClock = field(default_factory=WorldClock)
    alive: set[str] = field(default_factory=set)
    first_alive: dict[str, float] = field(default_factory=dict)  # node -> wall
    losses: dict[str, list[float]] = field(default_factory=dict)  # node -> walls of its losses
    achieved: dict[str, float] = field(default_factory=dict)  # task -> world sim time
    started: dict[str, tuple[float, tuple[str, ...]]] = field(default_factory=dict)  # first
    awards: list[AwardSeen] = field(default_factory=list)
    status: dict[str, Status] = field(default_factory=dict)
    world_state: WorldState | None = None
    world_state_env: Envelope | None = None
    on_message: list[MessageListener] = field(default_factory=list)
    on_liveness: list[LivenessListener] = field(default_factory=list)
    news: list[str] = field(default_factory=list)  # tasks achieved since the last look
    progress: dict[str, float] = field(default_factory=dict)  # task -> the world's progress
    progressed_at: float = 0.0  # sim time of the last task started, advanced or achieved
    notes: dict[str, str] = field(default_factory=dict)  # task -> why it is stuck, last said

    def __post_init__(self) -> None:
        robots = tuple(r.id for r in self.mission.robots)
        self.observer = Observer(EventLog(None), robots)
        self._seen = SeenFilter()
        self._subs: list = []
        self._mono_wall = time.monotonic

    def setup(self) -> None:
        keys = self.bus.keys
        self._subs.append(self.bus.subscribe(keys.world_state(), self._on_world,
                                             latest_only=True))
        for family in FAMILIES:
            self._subs.append(self.bus.subscribe(keys.family_all(family), self._on_message))
        self._subs.append(self.bus.watch_liveliness(self._on_liveliness))

    # ---------------------------------------------------------------- queries

    def now(self) -> float:
        """World sim time (estimated between world/state samples)."""
        return self.clock.now(self._mono_wall())

    @property
    def complete(self) -> bool:
        """Every task achieved; with optional tasks, every mandatory one achieved and every
        optional one achieved or closed for good (missions.optional)."""
        if len(self.achieved) == len(self.mission.tasks):
            return True
        if not any(t.optional for t in self.mission.tasks):
            return False
        done = set(self.achieved)
        return mission_over(self.mission, done,
                            closed_tasks(self.mission, self.now(), done, set(self.started)))

    def robots_alive(self) -> int:
        return sum(1 for r in self.mission.robots if r.id in self.alive)

    def commitments(self, robot: str) -> set[str]:
        """Unachieved tasks `robot` is committed to, as far as awards and its status tell."""
        tasks = {c.task for c in self.observer.coalitions.values()
                 if not c.closed and robot in c.members}
        st = self.status.get(robot)
        if st is not None and st.task:
            tasks.add(st.task)
        return {t for t in tasks if t not in self.achieved}

    def check_world(self, timeout: float = 1.0) -> None:
        """Ask the world's snapshot which tasks are achieved (covers a missed task event)."""
        for env in self.bus.get(self.bus.keys.snapshot(WORLD_NODE), timeout=timeout):
            if isinstance(env.body, Snapshot):
                for tb in env.body.tasks:
                    if tb.state == "achieved" and tb.task not in self.achieved:
                        self._achieve(tb.task, tb.end if tb.end >= 0 else self.now())

    # ---------------------------------------------------------------- handlers (in poll)

    def _on_world(self, key: str, env: Envelope) -> None:
        ws = env.body
        if isinstance(ws, WorldState):
            self.clock.observe(ws.time, ws.speed, self._mono_wall())
            self.world_state, self.world_state_env = ws, env
            for fn in self.on_message:
                fn(self.now(), key, env)

    def _on_message(self, key: str, env: Envelope) -> None:
        if not self._seen.fresh(env):
            return  # a copy (the network, or a misbehaving node, sent it twice)
        body, now = env.body, self.now()
        self.observer.on_message(now, env.sender, body)
        if isinstance(body, TaskEvent):
            self._task_progress(body, env.sim_time)
        elif isinstance(body, Leave) and body.reason == "stalled":
            self.notes[body.task] = f"{env.sender} gave it up ({body.detail or 'no progress'})"
        elif isinstance(body, Leave) and body.reason == "acquiesced":
            self.notes[body.task] = f"{env.sender} acquiesced ({body.detail or 'its strategy'})"
        if isinstance(body, TaskEvent) and body.state in ("started", "progress", "achieved"):
            if body.robots:  # the world's first report of work on it, and who did it
                self.started.setdefault(body.task, (env.sim_time, tuple(sorted(body.robots))))
            if body.state == "achieved":
                self._achieve(body.task, env.sim_time)
        elif isinstance(body, Award):
            self.awards.append(AwardSeen(self.wall(), now, body.task, body.auction_id,
                                         tuple(m.robot for m in body.members)))
        elif isinstance(body, Status):
            self.status[body.robot] = body
        for fn in self.on_message:
            fn(now, key, env)

    def _task_progress(self, ev: TaskEvent, t: float) -> None:
        """The run moves on when the world reports a task started, achieved or PROGRESS_STEP
        further done (a progress that only jitters is not progress)."""
        before = self.progress.get(ev.task, -1.0)
        if ev.state in ("started", "achieved") or ev.progress >= before + PROGRESS_STEP:
            self.progress[ev.task] = max(before, ev.progress)
            self.progressed_at = max(self.progressed_at, t)
        if ev.state in ("blocked", "interrupted") and ev.detail:
            self.notes[ev.task] = f"the world: {ev.detail}"

    def stalled_for(self) -> float:
        """Sim seconds since a task last started, advanced or was achieved."""
        return self.now() - self.progressed_at

    def stuck(self, limit: int = 8) -> str:
        """What is left and why, in a line: each actionable task's coalition and state and the
        last reason given for it; tasks still waiting on others are only counted."""
        left = [t for t in self.mission.tasks if t.id not in self.achieved]
        live = {c.task: c for c in self.observer.coalitions.values() if not c.closed}
        parts, waiting = [], 0
        for task in left:
            c = live.get(task.id)
            if c is None and any(d not in self.achieved for d in task.deps):
                waiting += 1
                continue
            if c is None:
                what = "nobody on it"
            else:
                what = ("executing" if c.executing else "forming") + " by " + \
                    ", ".join(sorted(c.members))
            note = self.notes.get(task.id)
            parts.append(f"{task.id} {what}" + (f" ({note})" if note else ""))
        out = "; ".join(parts[:limit]) + (f"; {len(parts) - limit} more" if len(parts) > limit
                                           else "")
        return out + (f"; {waiting} waiting on those" if waiting else "")

    def _on_liveliness(self, node: str, up: bool) -> None:
        # When the change reached this process, not when the loop came round to it: that is
        # the detection time a kill is measured by.
        wall, now = (self.bus.arrival or self.wall()), self.now()
        if up:
            self.alive.add(node)
            self.first_alive.setdefault(node, wall)
        else:
            self.alive.discard(node)
            self.losses.setdefault(node, []).append(wall)
        log.info("%s %s at t=%.3f", node, "alive" if up else "lost", now)
        self.observer.on_liveliness(now, node, up)
        for fn in self.on_liveness:
            fn(now, node, up)

    def _achieve(self, task: str, t: float) -> None:
        if task in self.mission.task_by_id and task not in self.achieved:
            self.progressed_at = max(self.progressed_at, t)
            self.achieved[task] = t
            self.news.append(task)

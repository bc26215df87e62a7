"""The world process: a `WorldSim` paced against the wall clock and wired to the bus.

One loop owns everything (docs/architecture.md §1; handlers run in `bus.poll()` on this
thread). Each iteration runs as many fixed physics steps as `(wall elapsed) x speed`
requires, in whole control periods, applying the commands and faults received in between; it
samples its state every STATE_PERIOD sim seconds for each robot's own `world/body/<id>` and
the moved objects (`world.telemetry`), publishes the whole `world/state` (DROP QoS, chosen by
the bus from the message type) from those samples at most every STATE_WALL_PERIOD wall seconds
(its readers, the monitor, the launcher and the live view, are people's views: at x10 a sample
every 0.05 sim s was 200 decodes a second in each of them), and every task event at once
(reliable, BLOCK). The `snapshot/world` queryable
runs on the transport's thread, so it only reads `self._snapshot`, a frozen `Snapshot` the loop
replaces after each batch of steps.

If the host cannot keep up with `speed`, sim time falls behind the wall clock; a backlog beyond
MAX_LAG sim seconds is dropped (the pacing origin moves up) rather than run in a burst, and the
speed really achieved is what `WorldState.speed` then reports.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from protocol.bus import Bus
from protocol.messages import Command, Envelope, Fault, Snapshot

from . import claims
from .sim import CONTROL_EVERY, WorldSim
from .space import DT
from .telemetry import AgentTelemetry

log = logging.getLogger("muster.world")

STATE_PERIOD = 1.0 / 20.0  # sim seconds between state samples (bodies, objects)
STATE_WALL_PERIOD = 0.1  # wall seconds at least between two world/state publications
MAX_LAG = 1.0  # sim seconds behind the clock before the backlog is dropped
MAX_BATCH_WALL = 0.05  # wall seconds of stepping before the loop polls the bus again

FrameHook = Callable[[WorldSim], None]


@dataclass
class RuntimeStats:
    commands: int = 0
    refused: int = 0
    held: int = 0  # of those, held back because another coalition works the task (claims)
    stale: int = 0  # commands older than one already applied (late or duplicated copies)
    faults: int = 0
    states: int = 0
    events: int = 0
    dropped_sim_time: float = 0.0  # sim seconds skipped because the host was too slow
    by_reason: dict[str, int] = field(default_factory=dict)


class WorldRuntime:
    """Runs `sim` over `bus` at `speed` x real time until `stop()`.

    Args:
        sim: the world (its `speed` is overwritten by the measured one when lagging).
        bus: a bus whose node is the world node ("world").
        speed: sim seconds per wall second.
        clock: wall clock in seconds (injected for tests).
        frame_every / on_frame: call `on_frame(sim)` every `frame_every` sim seconds (PNGs).
    """

    def __init__(self, sim: WorldSim, bus: Bus, speed: float = 1.0,
                 clock: Callable[[], float] = time.monotonic,
                 frame_every: float = 0.0, on_frame: FrameHook | None = None):
        self.sim, self.bus, self.speed, self.clock = sim, bus, speed, clock
        self.sim.speed = speed
        self.frame_every, self.on_frame = frame_every, on_frame
        self.stats = RuntimeStats()
        self._stop = False
        self._snapshot: Snapshot = sim.snapshot()
        self._next_state = 0.0
        self._next_world_state = 0.0  # sim time of the next world/state publication
        self._next_frame = 0.0
        self._subs: list = []
        self._last_cmd: dict[str, tuple[float, int]] = {}  # sender -> newest (sim time, seq)
        self.telemetry = AgentTelemetry()

    # ------------------------------------------------------------------ wiring

    def setup(self) -> None:
        """Subscribe to commands and faults, answer snapshots, then declare the token."""
        keys = self.bus.keys
        self._subs.append(self.bus.subscribe(keys.family_all("cmd"), self._on_command))
        self._subs.append(self.bus.subscribe(keys.family_all("fault"), self._on_fault))
        self._subs.append(self.bus.declare_queryable(keys.snapshot(self.bus.node),
                                                     lambda _k, _p: [self._snapshot]))
        self._subs.append(self.bus.watch_liveliness(self._on_liveliness))
        # Liveliness last: whoever sees the token can already reach every subscription.
        self.bus.declare_token()

    def _on_command(self, key: str, env: Envelope) -> None:
        body = env.body
        if not isinstance(body, Command):
            return
        # Each command replaces the previous one, so a late or repeated copy of an older
        # command must not undo a newer one: apply only what is newer from that sender, by
        # (send time, sequence) so that a restarted agent, counting from 1 again, still is.
        order = (env.sim_time, env.seq)
        if order <= self._last_cmd.get(env.sender, (-1.0, -1)):
            self.stats.stale += 1
            return
        self._last_cmd[env.sender] = order
        self.stats.commands += 1
        if not self.sim.apply(body):
            why = self.sim.last_refusal.get(body.robot, "?")
            self.stats.refused += 1
            if claims.HELD in why:
                self.stats.held += 1
            log.info("refused %s for %s: %s", body.kind, body.robot, why)

    def _on_liveliness(self, node: str, alive: bool) -> None:
        """A robot whose agent died lets go of what it holds, stops and leaves the floor: the
        item lies there for another robot to pick up, instead of riding on a dead body."""
        if node not in self.sim.bodies.robots:
            return
        if alive:
            self.sim.reinstate(node)
            return
        self.sim.retire(node)
        log.info("robot %s lost: released what it held, stopped, left the floor", node)

    def _on_fault(self, key: str, env: Envelope) -> None:
        if isinstance(env.body, Fault):
            self.stats.faults += 1
            if not self.sim.inject(env.body):
                log.warning("fault not applied: %s", self.sim.last_refusal.get(env.body.target))

    def stop(self) -> None:
        """Ask the loop to return (safe from a signal handler)."""
        self._stop = True

    # ------------------------------------------------------------------ loop

    def run(self) -> None:
        """Pace the sim until `stop()`; publishes the initial state first."""
        self._publish_state()
        wall0, sim0 = self.clock(), self.sim.time
        window = (wall0, sim0, False)  # (wall, sim, lagged) at the start of a 1 s window
        while not self._stop:
            now = self.clock()
            target = sim0 + (now - wall0) * self.speed
            lag = target - self.sim.time
            if lag > MAX_LAG:
                # Too slow for `speed`: keep at most MAX_LAG of backlog, drop the rest, rather
                # than bursting through it later.
                self.stats.dropped_sim_time += lag - MAX_LAG
                sim0 -= lag - MAX_LAG
                target = self.sim.time + MAX_LAG
                window = (window[0], window[1], True)
            if now - window[0] >= 1.0:
                window = self._measure(window, now)
            self.run_until(target)
            due = (self.sim.time + CONTROL_EVERY * DT - target) / self.speed
            self.bus.poll(timeout=min(max(due, 0.0), 0.05))

    def _measure(self, window: tuple[float, float, bool], now: float) -> tuple[float, float, bool]:
        """Report the speed really achieved over the last window when it lagged, else `speed`."""
        wall, simt, lagged = window
        achieved = (self.sim.time - simt) / max(now - wall, 1e-9)
        self.sim.speed = min(self.speed, achieved) if lagged else self.speed
        return (now, self.sim.time, False)

    def run_until(self, target: float) -> None:
        """Step whole control periods while sim time is below `target` (bounded wall time)."""
        sim = self.sim
        t_wall = self.clock()
        while sim.time + CONTROL_EVERY * DT <= target + 1e-9 and not self._stop:
            self.bus.poll(0.0)
            sim.step(CONTROL_EVERY - sim.steps % CONTROL_EVERY)
            self._publish_events()
            if sim.time + 1e-9 >= self._next_state:
                self._publish_state()
            frame_due = self.frame_every > 0 and sim.time + 1e-9 >= self._next_frame
            if self.on_frame is not None and frame_due:
                self._next_frame = sim.time + self.frame_every
                self.on_frame(sim)
            if self.clock() - t_wall > MAX_BATCH_WALL:
                break
        self._snapshot = sim.snapshot()

    def _publish_events(self) -> None:
        events = self.sim.drain_task_events()
        if events:
            # The snapshot first: whoever reacts to an event and asks gets at least that news.
            self._snapshot = self.sim.snapshot()
        for ev in events:
            self.bus.publish(ev, sim_time=self.sim.time)
            self.stats.events += 1

    def _publish_state(self) -> None:
        self._next_state = self.sim.time + STATE_PERIOD
        ws = self.sim.state()
        t = self.sim.time
        if t + 1e-9 >= self._next_world_state:
            self._next_world_state = t + max(STATE_PERIOD, STATE_WALL_PERIOD * self.speed)
            self.bus.publish(ws, sim_time=t)
            self.stats.states += 1
        for body in self.telemetry.bodies(ws):
            self.bus.publish(body, sim_time=t)
        moved = self.telemetry.objects(ws)
        if moved is not None:
            self.bus.publish(moved, sim_time=t)

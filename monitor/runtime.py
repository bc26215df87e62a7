"""The monitor process: listens to a whole mission, writes the run's event log, serves its
picture (docs/architecture.md §1, §7). It never publishes anything a robot acts on; the mission
completes without it, and a restarted monitor rebuilds its picture from `get snapshot/*`.

One loop owns everything (handlers run in `bus.poll()` on this thread); the `snapshot/monitor`
and `mission` queryables run on the transport's thread, so they only read `self._snapshot` and
`self._doc`, immutable values the loop replaces.

Restart (same run directory): the existing events.jsonl is read first, so the observer knows
what is already recorded (achievements, coalitions, deaths, message counts); new records are
appended after a `monitor_restart` record, and what happened while nobody listened is
reconstructed from the snapshots, flagged `recovered`.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from pathlib import Path

from missions.dump import dumps_mission
from missions.model import Mission
from protocol.bus import Bus, Subscription
from protocol.keys import MONITOR_NODE
from protocol.messages import MissionDoc, Snapshot

from .attach import attach, fetch_snapshots
from .events import EventLog, read_events
from .state import MissionState

log = logging.getLogger("muster.monitor")

SNAPSHOT_EVERY = 0.25  # wall s between refreshes of the served snapshot
FLUSH_EVERY = 5.0  # wall s between `messages` records
RECONCILE_EVERY = 2.0  # wall s between liveliness reconciliations (docs/zenoh.md §4)


class MonitorRuntime:
    """Runs the monitor of `mission` over `bus`, logging into `run_dir` until `stop()`.

    Args:
        mission: the mission as run (fleet resized).
        bus: a bus whose node is "monitor".
        run_dir: the run directory (events.jsonl, mission.toml).
        clock: wall clock (time.time; every record's `wall`).
        strategy, seed: for the run_start record (the launcher knows them; "" and 0 if not).
    """

    def __init__(self, mission: Mission, bus: Bus, run_dir: str | Path, *,
                 clock: Callable[[], float] = time.time, strategy: str = "", seed: int = 0,
                 flush_every: float = FLUSH_EVERY):
        self.mission, self.bus, self.clock = mission, bus, clock
        self.run_dir = Path(run_dir)
        self.strategy, self.seed, self.flush_every = strategy, seed, flush_every
        self.path = self.run_dir / "events.jsonl"
        self.restarted = False
        self.recovered = 0
        self._stop = False
        self._subs: list[Subscription] = []
        self._flushed_rejected: dict[str, int] = {}
        self._ended_achieved = False
        self._doc = MissionDoc(mission=mission.id, toml=dumps_mission(mission),
                               robots=tuple(r.id for r in mission.robots))
        self.state: MissionState | None = None
        self._snapshot: Snapshot | None = None

    # ------------------------------------------------------------------ wiring
    def setup(self) -> None:
        """Resume the log, subscribe, rebuild from snapshots, serve, then declare the token."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        _write_once(self.run_dir / "mission.toml", self._doc.toml)
        old = read_events(self.path) if self.path.exists() else []
        _end_torn_line(self.path)
        self.log = EventLog(self.path, clock=self.clock, keep=False)
        state = self.state = MissionState(self.mission, log=self.log)
        state.resume(old)
        self.restarted = any(e["kind"] == "run_start" for e in old)
        self._ended_achieved = any(e["kind"] == "run_end" and e.get("achieved") for e in old)
        now = self.clock()
        state.tick(now)
        if self.restarted:
            self.log.add(state.sim_time, "monitor_restart", resumed=len(old))
        else:
            self.log.add(0.0, "run_start", mission=self.mission.id, strategy=self.strategy,
                         robots=[r.id for r in self.mission.robots], seed=self.seed)
        self._subs = attach(self.bus, state, self.clock)
        self.recovered = state.rebuild(fetch_snapshots(self.bus), self.clock(),
                                       restart=self.restarted)
        state.reconcile_alive(self.bus.alive_nodes(), self.clock())
        self.bus.poll(timeout=0.0)  # the liveliness history and whatever came meanwhile
        self._snapshot = state.to_snapshot(self.bus.node)
        keys = self.bus.keys
        self._subs.append(self.bus.declare_queryable(keys.snapshot(self.bus.node),
                                                     lambda _k, _p: [self._snapshot]))
        self._subs.append(self.bus.declare_queryable(keys.mission_key(),
                                                     lambda _k, _p: [self._doc]))
        self.bus.declare_token()

    def stop(self) -> None:
        """Ask the loop to return (safe from a signal handler)."""
        self._stop = True

    # ------------------------------------------------------------------ loop
    def run(self) -> None:
        """Listen until `stop()`, then write the final records."""
        state = self.state
        assert state is not None, "setup() first"
        now = self.clock()
        next_snap, next_flush, next_check = now, now + self.flush_every, now + RECONCILE_EVERY
        while not self._stop:
            self.bus.poll(timeout=0.1)
            now = self.clock()
            state.tick(now)
            if state.resync_due:  # back from a cut: recover what happened meanwhile
                state.resync_due = False
                n = state.rebuild(fetch_snapshots(self.bus), self.clock())
                log.warning("link back: %d record(s) recovered from snapshots", n)
            if now >= next_snap:
                state.set_rejected(dict(self.bus.stats.rejected))
                self._snapshot = state.to_snapshot(self.bus.node)
                next_snap = now + SNAPSHOT_EVERY
            if now >= next_check:
                state.reconcile_alive(self.bus.alive_nodes(timeout=0.5), self.clock())
                next_check = now + RECONCILE_EVERY
            if now >= next_flush:
                self._flush()
                next_flush = now + self.flush_every
            if not self._ended_achieved and state.mission_over():
                self._end(True, "achieved")
        self.finish()

    def finish(self) -> None:
        """Final `messages` record, and a run_end if the mission was not achieved (stopped)."""
        if self.state is None or self.log._fh is None:
            return
        if self._ended_achieved:
            self._flush()
        else:
            self._end(self.state.mission_achieved(), "monitor stopped")
        self.log.close()

    def _flush(self) -> None:
        state = self.state
        rejected = dict(self.bus.stats.rejected)
        state.set_rejected(rejected)
        for reason, n in sorted(rejected.items()):
            new = n - self._flushed_rejected.get(reason, 0)
            if new > 0:
                self.log.add(state.sim_time, "rejected", node=self.bus.node, reason=reason,
                             count=new)
        self._flushed_rejected = rejected
        state.observer.flush_messages(state.sim_time, rejected)

    def _end(self, achieved: bool, reason: str) -> None:
        state = self.state
        self._flush()
        makespan = max(state.observer.achieved.values(), default=0.0)
        extra = {}
        if not self.strategy:
            seen = sorted({st.strategy for st in state.statuses.values() if st.strategy})
            extra["strategy"] = ",".join(seen)
        self.log.add(state.sim_time, "run_end", achieved=achieved,
                     makespan=round(makespan, 6) if achieved else None, reason=reason, **extra)
        self._ended_achieved = achieved
        log.info("run_end achieved=%s makespan=%.3f (%s)", achieved, makespan, reason)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs = []


def _write_once(path: Path, text: str) -> None:
    """Write `path` unless it exists (the launcher may have written it), atomically."""
    if path.exists():
        return
    tmp = path.with_name(f".{path.name}.{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    try:
        os.link(tmp, path)  # fails if someone else created it meanwhile: theirs wins
    except FileExistsError:
        pass
    finally:
        tmp.unlink()


def _end_torn_line(path: Path) -> None:
    """A predecessor killed mid-write left a line without its newline: end it, so the first
    new record is not glued to it (read_events skips the torn line)."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as fh:
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) != b"\n":
            fh.write(b"\n")

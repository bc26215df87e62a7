"""Applying `--fault` disruptions (muster.faultplan) during a `muster up` run.

The launcher calls `step()` every loop turn with the world's sim time; each disruption acts at
its time and records what happened (wall times, and when the team saw it) for the summary's
`faults`:

- freeze: SIGSTOP to the robot's process group, SIGCONT `duration` sim s later; `detected_ms`
  is SIGSTOP to the loss of its token at the launcher (the link lease), `rejoined_ms` SIGCONT
  to its token's return;
- restart: SIGKILL to the monitor's or the router's group, then the same command again (the
  router on its endpoint); `back_ms` is the new process's token (monitor) or the launcher's
  reconnection (router);
- flood: a `python -m muster.rogue` child signing as the robot for `duration` sim s (its
  duration in wall s at the run's speed); its counts come from its ROGUE_DONE line.

In a secured run (`--secure`) each tool connects as somebody the ACL knows (`access`): the
rogue with the credentials of the robot it signs as (a compromised robot: the router passes
what it puts on that robot's keys and refuses the rest), a restarted monitor or router with
the command line it had, credentials and ACL included.
"""

from __future__ import annotations

import logging
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .children import Child, signal_group
from .faultplan import FaultSpec
from .rundir import ProcInfo
from .zenoh_access import ZenohAccess

log = logging.getLogger("muster.up")

Spawn = Callable[[str, str, tuple[str, ...]], Child]  # (name, role, argv) -> child


@dataclass
class Applied:
    spec: FaultSpec
    t: float = -1.0  # sim time it acted
    wall: float = 0.0  # unix s
    end_wall: float = 0.0  # SIGCONT / restart / flood end
    detected_wall: float | None = None
    back_wall: float | None = None
    child: Child | None = None
    note: str = ""

    def to_json(self) -> dict:
        def ms(a: float | None, b: float) -> float | None:
            return None if a is None or not b else round((a - b) * 1000.0, 1)
        out = {"fault": str(self.spec), "kind": self.spec.kind, "target": self.spec.target,
               "at": round(self.t, 3), "wall": round(self.wall, 6)}
        if self.spec.kind == "freeze":
            out["detected_ms"] = ms(self.detected_wall, self.wall)
            out["rejoined_ms"] = ms(self.back_wall, self.end_wall)
        elif self.spec.kind == "restart":
            out["back_ms"] = ms(self.back_wall, self.wall)
        if self.note:
            out["note"] = self.note
        return out


@dataclass
class Disruptions:
    """The run's fault schedule and what it did."""

    specs: tuple[FaultSpec, ...]
    speed: float
    mission_id: str
    endpoint: str
    spawn: Spawn
    proc: Callable[[str], ProcInfo | None]  # the current process entry of a name
    access: Callable[[str], ZenohAccess] = lambda node: ZenohAccess()  # how a node connects
    applied: list[Applied] = field(default_factory=list)

    def step(self, now: float, alive: set[str], losses: dict[str, list[float]],
             connected: bool) -> list[str]:
        """Act on what is due at sim time `now`; returns lines to tell the user."""
        said = []
        done = {id(a.spec) for a in self.applied}
        for spec in self.specs:
            if id(spec) not in done and now >= spec.at:
                a = Applied(spec, t=now, wall=time.time())
                self.applied.append(a)
                said.append(self._start(a))
        for a in self.applied:
            said += self._follow(a, now, alive, losses, connected)
        return [s for s in said if s]

    # ---------------------------------------------------------------- start

    def _start(self, a: Applied) -> str:
        s = a.spec
        if s.kind == "freeze":
            info = self.proc(s.target)
            if info is None or not signal_group(info.pgid, signal.SIGSTOP):
                a.note = "not running"
                return f"cannot freeze {s.target}: not running"
            return f"froze {s.target} (SIGSTOP) at t={a.t:.2f} for {s.duration:g} s"
        if s.kind == "restart":
            info = self.proc(s.target)
            if info is not None:
                signal_group(info.pgid, signal.SIGKILL)
            argv = info.argv if info is not None else ()
            if not argv and s.target == "router":
                argv = (sys.executable, "-m", "muster", "router", "--listen", self.endpoint)
            a.child = self.spawn(s.target, s.target, tuple(argv))
            return f"restarted the {s.target} at t={a.t:.2f}"
        argv = (sys.executable, "-m", "muster.rogue", "--connect", self.endpoint, "--mission",
                self.mission_id, "--as", s.target, "--seconds", f"{s.duration / self.speed:g}",
                *self.access(s.target).argv())
        a.child = self.spawn(f"rogue-{s.target}", "rogue", argv)
        return f"a rogue signing as {s.target} floods for {s.duration:g} s from t={a.t:.2f}"

    # ---------------------------------------------------------------- follow

    def _follow(self, a: Applied, now: float, alive: set[str], losses: dict[str, list[float]],
                connected: bool) -> list[str]:
        s = a.spec
        out = []
        if s.kind == "freeze" and a.note != "not running":
            if a.detected_wall is None:  # (a loss after the thaw is something else's)
                later = [w for w in losses.get(s.target, [])
                         if a.wall <= w <= (a.end_wall or float("inf"))]
                if later:
                    a.detected_wall = later[0]
                    out.append(f"{s.target} (frozen) seen lost after "
                               f"{(later[0] - a.wall) * 1e3:.0f} ms")
            if not a.end_wall and now >= s.at + s.duration:
                if a.detected_wall is None:
                    a.note = "not seen lost while frozen"
                info = self.proc(s.target)
                if info is not None:
                    signal_group(info.pgid, signal.SIGCONT)
                a.end_wall = time.time()
                out.append(f"thawed {s.target} (SIGCONT) at t={now:.2f}")
            if a.end_wall and a.back_wall is None and s.target in alive \
                    and a.detected_wall is not None:
                a.back_wall = time.time()
                out.append(f"{s.target} rejoined {(a.back_wall - a.end_wall) * 1e3:.0f} ms "
                           "after SIGCONT")
        elif s.kind == "restart" and a.back_wall is None:
            # Back: the monitor's token again after its loss; through a restarted router, the
            # world's (every token vanished with the router and comes back through the new one).
            watched = "world" if s.target == "router" else s.target
            back = connected and watched in alive and \
                any(w >= a.wall for w in losses.get(watched, []))
            if back:
                a.back_wall = time.time()
                out.append(f"the {s.target} is back {(a.back_wall - a.wall) * 1e3:.0f} ms "
                           "after its restart")
        elif s.kind == "flood" and a.child is not None and not a.note:
            if a.child.popen.poll() is not None:
                done = [ln for ln in a.child.lines if ln.startswith("ROGUE_DONE")]
                a.note = done[-1].strip() if done else f"exit {a.child.popen.returncode}"
                a.end_wall = time.time()
                out.append(f"the rogue is done: {a.note}")
        return out

    def to_json(self) -> list[dict]:
        return [a.to_json() for a in self.applied]

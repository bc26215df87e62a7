"""`muster up --fault SPEC`: disruptions beyond a kill, applied at world (sim) times.

    freeze:ROBOT@T+D     SIGSTOP the robot's process at sim time T, SIGCONT it D sim s later
                         (its link lease expires: the team sees it lost and frees its tasks;
                         after SIGCONT it reconnects and rejoins)
    restart:monitor@T    SIGKILL the monitor and start it again (it rebuilds from snapshots)
    restart:router@T     SIGKILL the router and start it again on the same endpoint
    flood:ROBOT@T+D      a rogue process floods, signing as ROBOT, D sim s of duplicate, stale,
                         reordered, foreign-version, malformed and foreign-key messages
                         (muster.rogue)

Parsing only; the launcher applies them (muster.disrupt).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from missions.model import Mission

from .errors import UsageError

KINDS = ("freeze", "restart", "flood")
RESTARTABLE = ("monitor", "router")

_RE = re.compile(r"^(?P<kind>[a-z]+):(?P<target>[A-Za-z0-9_][A-Za-z0-9_.\-]*)"
                 r"@(?P<at>\d+(?:\.\d*)?)(?:\+(?P<dur>\d+(?:\.\d*)?))?$")


@dataclass(frozen=True)
class FaultSpec:
    kind: str  # freeze | restart | flood
    target: str  # a robot id, or monitor / router for restart
    at: float  # sim s
    duration: float = 0.0  # sim s (freeze, flood)

    def __str__(self) -> str:
        tail = f"+{self.duration:g}" if self.kind in ("freeze", "flood") else ""
        return f"{self.kind}:{self.target}@{self.at:g}{tail}"


def parse_faults(specs: list[str], mission: Mission) -> tuple[FaultSpec, ...]:
    """`--fault` specs, checked against the fleet; raises UsageError naming the bad one."""
    out = []
    for spec in specs:
        m = _RE.match(spec.strip())
        if not m:
            raise UsageError(f"--fault {spec!r}: expected freeze:ROBOT@T+D, restart:monitor@T, "
                             "restart:router@T or flood:ROBOT@T+D (T, D sim seconds)")
        kind, target = m["kind"], m["target"]
        at, dur = float(m["at"]), float(m["dur"] or 0.0)
        if kind not in KINDS:
            raise UsageError(f"--fault {spec!r}: unknown kind {kind!r} (one of "
                             f"{', '.join(KINDS)})")
        if kind == "restart":
            if target not in RESTARTABLE or m["dur"] is not None:
                raise UsageError(f"--fault {spec!r}: restart takes monitor@T or router@T")
        else:
            if target not in mission.robot_by_id:
                raise UsageError(f"--fault {spec!r}: no robot {target!r} in the fleet")
            if not dur > 0:
                raise UsageError(f"--fault {spec!r}: {kind} needs a duration, e.g. "
                                 f"{kind}:{target}@{at:g}+10")
        out.append(FaultSpec(kind, target, at, dur))
    return tuple(sorted(out, key=lambda f: f.at))

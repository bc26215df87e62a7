"""What the kinematic world of `muster sim` keeps per robot and per task.

Plain records: `muster.sim.kinematic` moves the bodies, `muster.sim.kinematic_tasks` gives each
task type its physics, and both read and write these.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from missions.model import Point, Task


@dataclass
class SimBody:
    robot: str
    pos: Point
    battery: float
    speed: float
    alive: bool = True
    stopped: bool = False
    # motion: from `a` at t0 to `b` at t1 (pos is `a` until then)
    a: Point = (0.0, 0.0)
    b: Point = (0.0, 0.0)
    t0: float = 0.0
    t1: float = -1.0
    work: str = ""  # task the body works on ("" none)
    kind: str = ""  # last command kind
    carrying: str = ""
    carrier: str = ""
    docked: str = ""
    token: int = 0  # invalidates scheduled completions of an older command

    def position(self, now: float) -> Point:
        if self.t1 <= self.t0 or now >= self.t1:
            return self.b if self.t1 >= 0 else self.pos
        f = (now - self.t0) / (self.t1 - self.t0)
        return (self.a[0] + (self.b[0] - self.a[0]) * f, self.a[1] + (self.b[1] - self.a[1]) * f)

    @property
    def moving(self) -> bool:
        return self.t1 >= 0


@dataclass
class TaskPhys:
    task: Task
    scale: float = 1.0  # actual / nominal duration
    achieved: bool = False
    started: bool = False
    running_since: float = -1.0
    done_work: float = 0.0  # seconds of work accumulated (dwell)
    token: int = 0
    visited: set[int] = field(default_factory=set)  # inspect points seen
    blocked_since: float = -1.0
    robots: tuple[str, ...] = ()

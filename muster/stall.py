"""When `muster up` calls a run stalled: no task started, advanced or achieved for a bound.

Members give up a task they make no progress on (agent.watchdog), and the team takes it over;
the run-level bound must leave room for that, so it is twice the longest give-up bound of the
mission's tasks (at its slowest robot's speed, with a drive across the arena), plus that drive:
a team that recovers does so well inside it, and one that cannot is stopped, with what is stuck
and why, rather than left running until the timeout.
"""

from __future__ import annotations

import math

from agent.strategy import CoreConfig
from missions.timing import stall_bound
from missions.model import Mission


def run_stall_bound(mission: Mission, stall_after: float = CoreConfig.stall_after) -> float:
    """Sim seconds without task progress after which the run is stalled."""
    slowest = min((mission.robot_type(r.id).speed for r in mission.robots), default=1.0)
    a = mission.arena
    drive = 0.0 if mission.zero_travel else math.hypot(a.width, a.height) / max(slowest, 1e-6)
    worst = max((stall_bound(mission, t, slowest, stall_after, drive) for t in mission.tasks),
                default=stall_after)
    return 2.0 * worst + drive

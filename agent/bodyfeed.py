"""From the world's telemetry to the core's `BodyUpdate`s (what the sim world reports directly).

`world/body/<robot>` arrives up to 10 times per sim second while the body moves; the core needs
to hear about its own body when something it reacts to changed (arrival: the moving flag; a
grip: the held item; a fault: stopped; a refused command: the task) or the position moved
noticeably, and at least every PERIOD sim seconds so its battery and position stay fresh. Pure:
sim time is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from protocol.messages import RobotState

from .events import BodyUpdate

MOVING_SPEED = 0.02  # m/s: above this the body counts as moving
MOVED = 0.02  # m: a position change that is worth an update
PERIOD = 0.5  # sim s: an update at least this often, even when nothing changed


@dataclass
class BodyFeed:
    """Turns this robot's `RobotState`s into `BodyUpdate`s, only when worth one."""

    robot: str
    _last: BodyUpdate | None = None

    def update(self, rs: RobotState, now: float) -> BodyUpdate | None:
        """The BodyUpdate to feed for this sample, or None when nothing worth it changed."""
        up = BodyUpdate(now=now, x=rs.x, y=rs.y, battery=rs.battery,
                        moving=rs.speed > MOVING_SPEED, carrying=rs.carrying,
                        stopped=rs.stopped, task=rs.task)
        last = self._last
        if last is not None and not self._changed(last, up) and now - last.now < PERIOD:
            return None
        self._last = up
        return up

    @staticmethod
    def _changed(a: BodyUpdate, b: BodyUpdate) -> bool:
        return (a.moving != b.moving or a.carrying != b.carrying or a.stopped != b.stopped
                or a.task != b.task or math.hypot(a.x - b.x, a.y - b.y) > MOVED)

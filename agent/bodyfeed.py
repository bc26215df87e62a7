"""From the world's telemetry to the core's `BodyUpdate`s and `WorldObjects` (what the sim world
reports directly).

`world/state` arrives 20 times per sim second with every robot's body; the core needs to hear
about its own body when something it reacts to changed (arrival: the moving flag; a grip: the
held item; a fault: stopped) or the position moved noticeably, and at least every PERIOD sim
seconds so its battery and position stay fresh. Pure: sim time is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from protocol.messages import ObjectState, RobotState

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
                        stopped=rs.stopped)
        last = self._last
        if last is not None and not self._changed(last, up) and now - last.now < PERIOD:
            return None
        self._last = up
        return up

    @staticmethod
    def _changed(a: BodyUpdate, b: BodyUpdate) -> bool:
        return (a.moving != b.moving or a.carrying != b.carrying or a.stopped != b.stopped
                or math.hypot(a.x - b.x, a.y - b.y) > MOVED)


OBJECT_MOVED = 0.1  # m: an object displacement worth telling the core


@dataclass
class ObjectFeed:
    """Turns the objects of `world/state` into the ones worth a `WorldObjects` event: all of
    them the first time (a restarted robot learns where boxes and items are now), then those
    that moved or changed holder; the core plans pushes and pick-ups from there."""

    _last: dict[str, tuple[float, float, str]] = field(default_factory=dict)

    def update(self, objects: tuple[ObjectState, ...]) -> tuple[ObjectState, ...]:
        moved = []
        for o in objects:
            prev = self._last.get(o.id)
            if prev is None or prev[2] != o.held_by or \
                    math.hypot(o.x - prev[0], o.y - prev[1]) > OBJECT_MOVED:
                self._last[o.id] = (o.x, o.y, o.held_by)
                moved.append(o)
        return tuple(moved)

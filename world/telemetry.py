"""What the world tells each agent about its own body and about moved objects (protocol 1.1).

`world/state` carries every robot and object and goes to the monitor and the launcher; an agent
needs only its own body and the objects that moved, and decoding the whole state 20 times per
sim second in every agent process cost more CPU than their decisions at 30 robots (220 µs per
decode at 30 robots and 60 objects, against 9 µs for one `BodyState`). So the world also sends:

- `world/body/<robot>`: that robot's `BodyState` within BODY_PERIOD sim seconds of a change the
  agent reacts to (starting or stopping, task, holder, stop), and every POSE_PERIOD otherwise
  (its agent's clock, battery and position);
- `world/objects`: the boxes and items that changed holder since the previous one, at once, and
  those that moved more than OBJECT_MOVED, at most every OBJECTS_PERIOD (reliable; the snapshot
  has them all).

Every agent process pays for each sample it receives (its pump, decode and core), and at 30
robots the bodies of moving robots (every 0.1 sim s) and the moved objects (every 0.25 sim s)
were 60 % of what an agent received: a moving body's position every 0.5 sim s is enough for an
agent (it reacts to arrivals, which come as the stop of its body, and its peers plan from
statuses), and a moved object's every second.

Pure: sim time and the state are passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from protocol.messages import BodyState, ObjectsMoved, ObjectState, RobotState, WorldState

BODY_PERIOD = 0.1  # sim s at most from a change of a body's signature to its update
POSE_PERIOD = 0.5  # sim s between the updates of a body otherwise (moving or at rest)
OBJECTS_PERIOD = 1.0  # sim s at least between two ObjectsMoved for moves alone
OBJECT_MOVED = 0.1  # m: an object displacement worth telling the agents


def _signature(rs: RobotState) -> tuple:
    return (rs.task, rs.carrying, rs.carrier, rs.stopped, rs.speed > 0.02)


@dataclass
class AgentTelemetry:
    """Chooses, at each world/state sample, the bodies and objects worth sending to agents."""

    _bodies: dict[str, tuple[float, tuple]] = field(default_factory=dict)
    _objects: dict[str, tuple[float, float, str]] = field(default_factory=dict)
    _objects_at: float = -math.inf

    def bodies(self, ws: WorldState) -> list[BodyState]:
        """The `BodyState`s to publish for this sample."""
        out = []
        t = ws.time
        for rs in ws.robots:
            last = self._bodies.get(rs.id)
            sig = _signature(rs)
            if last is not None:
                at, was = last
                if t - at < (BODY_PERIOD if was != sig else POSE_PERIOD) - 1e-9:
                    continue
            self._bodies[rs.id] = (t, sig)
            out.append(BodyState(time=t, speed=ws.speed, robot=rs))
        return out

    def objects(self, ws: WorldState) -> ObjectsMoved | None:
        """The `ObjectsMoved` to publish for this sample, if any object changed holder or (once
        OBJECTS_PERIOD passed) moved enough."""
        due = ws.time - self._objects_at >= OBJECTS_PERIOD - 1e-9
        moved: list[ObjectState] = []
        for o in ws.objects:
            prev = self._objects.get(o.id)
            if prev is None:
                self._objects[o.id] = (o.x, o.y, o.held_by)  # the mission says where it starts
            elif prev[2] != o.held_by or (
                    due and math.hypot(o.x - prev[0], o.y - prev[1]) > OBJECT_MOVED):
                self._objects[o.id] = (o.x, o.y, o.held_by)
                moved.append(o)
        if not moved:
            return None
        if due:
            self._objects_at = ws.time
        return ObjectsMoved(time=ws.time, objects=tuple(moved))

"""Immediate body actions: grip and release an item, board and alight a carrier, displace.

A held item is snapped to the gripper (the robot's centre) and attached by a pivot joint, so it
moves with the robot and adds to the load its motor drives; a boarded robot likewise rides on
its carrier's centre, its own motor taken out of the space and its shape made a ghost so it
collides with nothing while aboard.
"""

from __future__ import annotations

import math

import pymunk

from missions.model import Mission, Point
from protocol.messages import Command

from .bodies import ItemBody, RobotBody
from .space import CAT_BOX, CAT_OBSTACLE, CAT_ROBOT, CAT_WALL, GHOST_FILTER, ROBOT_FILTER, Bodies

GRIP_REACH = 0.15  # m beyond touching at which an item can still be gripped
BOARD_REACH = 0.5  # m between the two robots' edges: adjacent (local avoidance keeps a gap)
# A robot grips with one of these capabilities (rating > 0), or when it fills a role of the carry
# task its command names (a mission may call its gripper something else).
GRIP_CAPS = ("grip", "gripper", "manipulator", "arm")
_FREE = pymunk.ShapeFilter(mask=CAT_WALL | CAT_OBSTACLE | CAT_ROBOT | CAT_BOX)


class Handling:
    def __init__(self, mission: Mission, bodies: Bodies):
        self.mission = mission
        self.b = bodies

    def act(self, rb: RobotBody, cmd: Command) -> str | None:
        """Run grip/release/board/alight for `rb`; returns a refusal reason or None."""
        if cmd.kind == "grip":
            return self.grip(rb, cmd.target, cmd.task)
        if cmd.kind == "release":
            return self.release(rb)
        if cmd.kind == "board":
            return self.board(rb, cmd.target)
        if cmd.kind == "alight":
            return self.alight(rb)
        return f"unknown command kind {cmd.kind!r}"

    def can_grip(self, rb: RobotBody, task_id: str) -> bool:
        if any(rb.has(c) for c in GRIP_CAPS):
            return True
        task = self.mission.task_by_id.get(task_id)
        return (task is not None and task.type == "carry"
                and any(rb.has_all(r.caps) for r in task.roles))

    def grip(self, rb: RobotBody, item_id: str, task_id: str = "") -> str | None:
        item = self.b.items.get(item_id)
        if item is None:
            return f"unknown item {item_id!r}"
        if rb.carrying:
            return f"already holding {rb.carrying}"
        if item.held_by:
            return f"{item_id} is held by {item.held_by}"
        if not self.can_grip(rb, task_id):
            return "no gripper"
        p, q = rb.body.position, item.body.position
        if math.hypot(p.x - q.x, p.y - q.y) > rb.radius + item.radius + GRIP_REACH:
            return f"{item_id} out of reach"
        item.body.position = p
        item.body.velocity = rb.body.velocity
        joint = pymunk.PivotJoint(rb.body, item.body, (0, 0), (0, 0))
        self.b.space.add(joint)
        rb.grip, rb.carrying = joint, item_id
        item.held_by, item.picked = rb.id, True
        return None

    def release(self, rb: RobotBody) -> str | None:
        if not rb.carrying:
            return "holding nothing"
        item = self.b.items[rb.carrying]
        self.b.space.remove(rb.grip)
        item.body.velocity = (0.0, 0.0)
        item.body.angular_velocity = 0.0
        rb.grip, rb.carrying, item.held_by = None, "", ""
        return None

    def board(self, rb: RobotBody, carrier_id: str) -> str | None:
        carrier = self.b.robots.get(carrier_id)
        if carrier is None or carrier is rb:
            return f"no carrier {carrier_id!r}"
        if rb.carrier or carrier.carrier or rb.passengers:
            return "boarding chains are not allowed"
        p, q = rb.body.position, carrier.body.position
        if math.hypot(p.x - q.x, p.y - q.y) > rb.radius + carrier.radius + BOARD_REACH:
            return f"{carrier_id} is not adjacent"
        space = self.b.space
        space.remove(rb.motor)
        rb.shape.filter = GHOST_FILTER
        rb.body.position = q
        rb.body.velocity = carrier.body.velocity
        rb.ride = pymunk.PivotJoint(carrier.body, rb.body, (0, 0), (0, 0))
        space.add(rb.ride)
        rb.carrier = carrier.id
        carrier.passengers.append(rb.id)
        rb.docked = ""
        return None

    def alight(self, rb: RobotBody) -> str | None:
        if not rb.carrier:
            return "not boarded"
        carrier = self.b.robots[rb.carrier]
        space = self.b.space
        space.remove(rb.ride)
        carrier.passengers.remove(rb.id)
        rb.ride, rb.carrier = None, ""
        spot = self.free_spot(carrier.body.position, carrier.radius + rb.radius + 0.05,
                              rb.radius, carrier.heading)
        rb.body.position = spot
        rb.body.velocity = (0.0, 0.0)
        rb.ctrl.position = spot
        rb.ctrl.velocity = (0.0, 0.0)
        rb.shape.filter = ROBOT_FILTER
        space.add(rb.motor)
        rb.last_pos = rb.odo_pos = spot  # stepping off is not driving
        return None

    def free_spot(self, centre, dist: float, radius: float, heading: float) -> Point:
        """First collision-free point at `dist` around `centre`, starting on the right side."""
        a = self.mission.arena
        first: Point | None = None
        for k in range(12):
            ang = heading - math.pi / 2.0 + k * math.pi / 6.0
            p = (centre[0] + dist * math.cos(ang), centre[1] + dist * math.sin(ang))
            if not (radius <= p[0] <= a.width - radius and radius <= p[1] <= a.height - radius):
                continue
            first = first or p
            if self.b.space.point_query_nearest(p, radius, _FREE) is None:
                return p
        return first or (float(centre[0]), float(centre[1]))

    def drop(self, item: ItemBody) -> None:
        """Make whoever holds `item` let go of it (fault displacement)."""
        if item.held_by:
            self.release(self.b.robots[item.held_by])

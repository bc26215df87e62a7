"""Build the pymunk space from a mission: walls, obstacles, robots, boxes, items.

Top-down physics: there is no gravity in the plane, so ground friction is a pivot joint from each
body to the static body with `max_bias = 0` (velocity only) and `max_force` = the friction force,
as in pymunk's tank example. A box with friction force mass*g*mu therefore stays put until the
pushers' forces together exceed it: how many robots a box needs follows from the physics.
Robots are driven the same way: a motor pivot joint to a kinematic control body whose velocity is
the commanded one, limited to the robot's max force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk
import pymunk.batch as pb

from missions.model import Charger, Mission

from .bodies import BoxBody, ItemBody, RobotBody
from .planner import Planner

G = 9.81  # m/s^2
DT = 1.0 / 120.0  # physics step, sim seconds
WALL_RADIUS = 0.05
ROBOT_FRICTION = 0.0  # surface friction of robot shapes (pymunk multiplies the two shapes')
BOX_FRICTION = 0.4

# Collision categories: items never collide (they lie on the ground or ride in a gripper);
# a boarded robot rides on its carrier and collides with nothing.
CAT_WALL, CAT_OBSTACLE, CAT_ROBOT, CAT_BOX, CAT_ITEM = 1, 2, 4, 8, 16
SOLID = CAT_WALL | CAT_OBSTACLE | CAT_ROBOT | CAT_BOX
ROBOT_FILTER = pymunk.ShapeFilter(categories=CAT_ROBOT, mask=SOLID)
GHOST_FILTER = pymunk.ShapeFilter(categories=CAT_ROBOT, mask=0)
# A robot whose agent died is taken off the floor (as if towed away): nothing collides with it
# and no controller steers around it, so it cannot wall off the item it was about to pick.
RETIRED_FILTER = pymunk.ShapeFilter(categories=0, mask=0)
BOX_FILTER = pymunk.ShapeFilter(categories=CAT_BOX, mask=SOLID)
ITEM_FILTER = pymunk.ShapeFilter(categories=CAT_ITEM, mask=0)


@dataclass(eq=False)
class Bodies:
    """Everything the sim owns, by id; insertion order = mission order (determinism)."""

    space: pymunk.Space
    robots: dict[str, RobotBody] = field(default_factory=dict)
    boxes: dict[str, BoxBody] = field(default_factory=dict)
    items: dict[str, ItemBody] = field(default_factory=dict)
    chargers: dict[str, Charger] = field(default_factory=dict)
    planners: dict[float, Planner] = field(default_factory=dict)


def build(mission: Mission) -> Bodies:
    space = pymunk.Space(threaded=False)
    space.iterations = 12
    bodies = Bodies(space)
    _walls(space, mission)
    for r in mission.robots:
        bodies.robots[r.id] = _robot(space, mission, r.id)
    for b in mission.boxes:
        bodies.boxes[b.id] = _box(space, b.id, b.pos, b.size, b.mass, b.friction)
    for it in mission.items:
        bodies.items[it.id] = _item(space, it.id, it.pos, it.mass, it.radius)
    bodies.chargers = {c.id: c for c in mission.arena.chargers}
    a = mission.arena
    for rb in bodies.robots.values():
        if rb.radius not in bodies.planners:
            bodies.planners[rb.radius] = Planner(a.width, a.height, a.obstacles, rb.radius)
    return bodies


def _walls(space: pymunk.Space, mission: Mission) -> None:
    w, h = mission.arena.width, mission.arena.height
    sb = space.static_body
    for a, b in (((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))):
        seg = pymunk.Segment(sb, a, b, WALL_RADIUS)
        seg.filter = pymunk.ShapeFilter(categories=CAT_WALL)
        seg.friction = 0.2
        space.add(seg)
    for o in mission.arena.obstacles:
        corners = [(o.xmin, o.ymin), (o.xmax, o.ymin), (o.xmax, o.ymax), (o.xmin, o.ymax)]
        poly = pymunk.Poly(sb, corners)
        poly.filter = pymunk.ShapeFilter(categories=CAT_OBSTACLE)
        poly.friction = 0.2
        space.add(poly)


def _robot(space: pymunk.Space, mission: Mission, robot_id: str) -> RobotBody:
    rtype = mission.robot_type(robot_id)
    x, y, theta = mission.robot_by_id[robot_id].pose
    # Infinite moment: a robot is a holonomic disc; its heading is tracked by the controller.
    body = pymunk.Body(rtype.mass, math.inf)
    body.position = (x, y)
    shape = pymunk.Circle(body, rtype.radius)
    shape.friction = ROBOT_FRICTION
    shape.filter = ROBOT_FILTER
    ctrl = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    ctrl.position = (x, y)
    motor = pymunk.PivotJoint(ctrl, body, (0, 0), (0, 0))
    motor.max_bias = 0.0
    motor.max_force = rtype.force
    space.add(body, shape, ctrl, motor)
    return RobotBody(id=robot_id, type=rtype, body=body, shape=shape, ctrl=ctrl, motor=motor,
                     radius=rtype.radius, caps=dict(rtype.capabilities),
                     battery=rtype.battery.capacity, heading=theta,
                     last_pos=(x, y), odo_pos=(x, y), goal=(x, y))


def _box(space: pymunk.Space, box_id: str, pos, size, mass: float, mu: float) -> BoxBody:
    body = pymunk.Body(mass, pymunk.moment_for_box(mass, size))
    body.position = pos
    shape = pymunk.Poly.create_box(body, size)
    shape.friction = BOX_FRICTION
    shape.filter = BOX_FILTER
    ff = mass * G * mu
    fric = pymunk.PivotJoint(space.static_body, body, (0, 0), (0, 0))
    fric.max_bias = 0.0
    fric.max_force = ff
    # Rotational ground friction: the friction force acting on an average lever of the footprint.
    spin = pymunk.GearJoint(space.static_body, body, 0.0, 1.0)
    spin.max_bias = 0.0
    spin.max_force = ff * (size[0] + size[1]) / 6.0
    space.add(body, shape, fric, spin)
    return BoxBody(box_id, body, shape, (size[0] / 2.0, size[1] / 2.0), ff, fric, spin)


def _item(space: pymunk.Space, item_id: str, pos, mass: float, radius: float) -> ItemBody:
    body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0.0, radius))
    body.position = pos
    shape = pymunk.Circle(body, radius)
    shape.filter = ITEM_FILTER
    space.add(body, shape)
    return ItemBody(item_id, body, shape, radius)


_F = pb.BodyFields
_FIELDS = _F.BODY_ID | _F.ANGLE | _F.POSITION | _F.VELOCITY
_LAYOUT = pb.get_body_layout(_FIELDS)
_STRIDE = _LAYOUT.float_stride
_POS = _LAYOUT[pb.BodyFields.POSITION][0]
_VEL = _LAYOUT[pb.BodyFields.VELOCITY][0]
_ANG = _LAYOUT[pb.BodyFields.ANGLE][0]
_COLS = np.array([_POS, _POS + 1, _VEL, _VEL + 1, _ANG])
_VEL_ONLY = pb.BodyFields.VELOCITY
assert pb.get_body_layout(_VEL_ONLY).float_stride == 2


class BodyTable:
    """All dynamic and kinematic bodies read, and motor targets written, in one C call each.

    `read()` returns an (n, 5) array of x, y, vx, vy, angle for the `tracked` bodies, in the
    order given. `drive(v)` sets the velocity of the `driven` (kinematic control) bodies by
    writing the velocity of every body back (pymunk.batch sets all bodies in the space's own
    order): the others get the values just read, so nothing else changes as long as no step
    runs between the read and the write. Rows are matched by body id; the match is cached while
    the space's body order stays the same.
    """

    def __init__(self, space: pymunk.Space, tracked: list[pymunk.Body],
                 driven: list[pymunk.Body]):
        self.space = space
        self.tracked = np.array([b.id for b in tracked], dtype=np.uintp)
        self.driven = np.array([b.id for b in driven], dtype=np.uintp)
        self._drive_rows = np.zeros(0, dtype=np.intp)
        self.buf = pb.Buffer()
        self.out = pb.Buffer()
        self._seen: np.ndarray | None = None
        self._rows = np.zeros(0, dtype=np.intp)
        self._raw = np.zeros((0, _STRIDE))
        self._ids = np.zeros(0, dtype=np.uintp)

    def read(self) -> np.ndarray:
        self.buf.clear()
        pb.get_space_bodies(self.space, _FIELDS, self.buf)
        ids = np.frombuffer(self.buf.int_buf(), dtype=np.uintp)
        self._raw = np.frombuffer(self.buf.float_buf(), dtype=np.float64).reshape(-1, _STRIDE)
        if self._seen is None or not np.array_equal(ids, self._seen):
            self._seen = ids.copy()
            order = np.argsort(ids, kind="stable")
            self._rows = order[np.searchsorted(ids[order], self.tracked)]
            self._drive_rows = order[np.searchsorted(ids[order], self.driven)]
        return self._raw[self._rows][:, _COLS]

    def drive(self, v: np.ndarray) -> None:
        """Set velocity `v` (k, 2) on the `driven` bodies, right after a `read()`."""
        vel = self._raw[:, _VEL:_VEL + 2].copy()
        vel[self._drive_rows] = v
        self._vel = np.ascontiguousarray(vel).ravel()  # keep the storage alive while exported
        self.out.set_float_buf(self._vel)
        pb.set_space_bodies(self.space, _VEL_ONLY, self.out)

"""Mutable records of what lives in the space: robots, boxes, items (pymunk handles + state).

These are the world's own bookkeeping, never sent anywhere; `WorldSim.state()` turns them into
the wire's `RobotState` / `ObjectState`. Slots keep attribute access cheap in the control loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pymunk

from missions.model import Point, RobotType
from protocol.messages import Command

# Controller modes (what the body is doing between commands).
IDLE, GOTO, PUSH, DOCK, DWELL, INSPECT = range(6)
MODE_NAMES = ("idle", "goto", "push", "dock", "dwell", "inspect")


@dataclass(eq=False, slots=True)
class RobotBody:
    id: str
    type: RobotType
    body: pymunk.Body
    shape: pymunk.Circle
    ctrl: pymunk.Body  # kinematic body whose velocity the motor joint tracks
    motor: pymunk.PivotJoint  # max_force = the robot's drive force (tank-example friction)
    radius: float
    caps: dict[str, float]  # current ratings c(r, a); faults may degrade them
    battery: float
    speed_scale: float = 1.0
    retired: bool = False  # its agent died: off the floor (see WorldSim.retire)
    force_scale: float = 1.0
    heading: float = 0.0
    # Last command and what the controller makes of it.
    command: Command | None = None
    task: str = ""
    coalition: str = ""  # the coalition that command serves (world.claims)
    mode: int = IDLE
    path: list[Point] = field(default_factory=list)  # remaining waypoints (GOTO/DOCK/approach)
    path_goal: Point | None = None  # point the current path was planned to
    goal: Point = (0.0, 0.0)
    tol: float = 0.1  # arrival tolerance at the final waypoint
    arrived: bool = False
    pushing: bool = False  # in contact with its box and driving it (push phase)
    push_phase: int = 0  # 0 approach, 1 push
    box: str = ""  # PUSH target
    charger: str = ""  # DOCK target (docked when arrived)
    docked: str = ""  # charger id while docked
    carrying: str = ""  # held item id
    grip: pymunk.Constraint | None = None
    carrier: str = ""  # robot this one rides
    ride: pymunk.Constraint | None = None
    passengers: list[str] = field(default_factory=list)
    fault_stopped: bool = False
    empty: bool = False
    # Progress watch for the stuck detector (best distance to the goal and since when), and
    # odometry for the battery.
    watch_best: float = math.inf
    watch_t: float = 0.0
    last_pos: Point = (0.0, 0.0)  # position at the last control tick
    odo_pos: Point = (0.0, 0.0)  # position at the last battery update
    odometer: float = 0.0  # metres driven

    @property
    def speed(self) -> float:
        return self.type.speed * self.speed_scale

    @property
    def force(self) -> float:
        return self.type.force * self.force_scale

    @property
    def stopped(self) -> bool:
        return self.fault_stopped or self.empty

    def has(self, cap: str) -> bool:
        return self.caps.get(cap, 0.0) > 0.0

    def has_all(self, caps: tuple[str, ...]) -> bool:
        return all(self.caps.get(c, 0.0) > 0.0 for c in caps)


@dataclass(eq=False, slots=True)
class BoxBody:
    id: str
    body: pymunk.Body
    shape: pymunk.Poly
    half: Point  # half extents in the box frame
    friction_force: float  # mass * g * friction: what the pushers must exceed together
    friction: pymunk.PivotJoint
    spin: pymunk.GearJoint


@dataclass(eq=False, slots=True)
class ItemBody:
    id: str
    body: pymunk.Body
    shape: pymunk.Circle
    radius: float
    held_by: str = ""
    picked: bool = False  # ever held (a carry task needs a pick-up, not an item lying there)

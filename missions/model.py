"""The mission model (docs/architecture.md §3): a DAG of tasks, a fleet of typed robots, an
arena, objects.

Plain frozen dataclasses, built only by the loader (`missions.loader`), the PSPLIB importer and
the generators, which validate everything; code that receives a `Mission` trusts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from protocol.messages import Role

TASK_TYPES = ("push", "carry", "inspect", "dwell", "recharge", "board")

Point = tuple[float, float]


@dataclass(frozen=True)
class Rect:
    xmin: float
    ymin: float
    xmax: float
    ymax: float

    @property
    def center(self) -> Point:
        return ((self.xmin + self.xmax) / 2.0, (self.ymin + self.ymax) / 2.0)

    @property
    def size(self) -> Point:
        return (self.xmax - self.xmin, self.ymax - self.ymin)

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (self.xmin + margin <= x <= self.xmax - margin
                and self.ymin + margin <= y <= self.ymax - margin)


@dataclass(frozen=True)
class Zone:
    id: str
    rect: Rect


@dataclass(frozen=True)
class Charger:
    id: str
    pos: Point
    rate: float = 0.0  # energy per second; 0 = use the robot type's own charge rate


@dataclass(frozen=True)
class Arena:
    width: float
    height: float
    zones: tuple[Zone, ...] = ()
    chargers: tuple[Charger, ...] = ()
    obstacles: tuple[Rect, ...] = ()

    def zone(self, zone_id: str) -> Zone:
        for z in self.zones:
            if z.id == zone_id:
                return z
        raise KeyError(zone_id)

    def charger(self, charger_id: str) -> Charger:
        for c in self.chargers:
            if c.id == charger_id:
                return c
        raise KeyError(charger_id)

    def inside(self, x: float, y: float) -> bool:
        return 0.0 <= x <= self.width and 0.0 <= y <= self.height


@dataclass(frozen=True)
class Battery:
    """Consumable capacity (DPTSS Algorithm 2; RETIRE §3.4's battery levels)."""

    capacity: float = 1000.0  # energy units
    move: float = 1.0  # per metre driven
    work: float = 0.5  # per second pushing, carrying or dwelling on a task
    idle: float = 0.0  # per second otherwise
    charge: float = 50.0  # per second docked at a charger


@dataclass(frozen=True)
class RobotType:
    name: str
    capabilities: dict[str, float]  # c(r, a) in [0, 1] (HETERO §3.3); 0: the capability is absent
    speed: float = 1.0  # m/s
    force: float = 20.0  # N, max push/drive force
    radius: float = 0.25  # m
    mass: float = 10.0  # kg
    battery: Battery = field(default_factory=Battery)

    @cached_property
    def cap_set(self) -> frozenset[str]:
        """Capabilities this type really has (rating > 0)."""
        return frozenset(c for c, v in self.capabilities.items() if v > 0.0)

    def has(self, cap: str) -> bool:
        return cap in self.cap_set

    def has_all(self, caps: tuple[str, ...]) -> bool:
        return self.cap_set.issuperset(caps)

    def rating(self, caps: tuple[str, ...]) -> float:
        """u = sum of c(r, a) over the required abilities (HETERO §4.1)."""
        return sum(self.capabilities.get(c, 0.0) for c in caps)


@dataclass(frozen=True)
class Robot:
    id: str
    type: str
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Box:
    id: str
    pos: Point
    size: Point = (0.6, 0.6)
    mass: float = 10.0  # kg
    friction: float = 0.5  # ground friction coefficient; friction force = mass * g * friction


@dataclass(frozen=True)
class Item:
    id: str
    pos: Point
    mass: float = 0.5
    radius: float = 0.1


@dataclass(frozen=True)
class Task:
    """The paper's septuple: id, type, reqcap/reqno (as roles), deps, relinfo (the rest)."""

    id: str
    type: str  # one of TASK_TYPES
    roles: tuple[Role, ...]
    deps: tuple[str, ...] = ()
    location: Point | None = None  # where work starts (dwell place, pick-up point, first point)
    object: str = ""  # box (push) or item (carry) id
    target: str = ""  # zone (push, carry, board), charger (recharge)
    points: tuple[Point, ...] = ()  # inspect
    duration: float = 0.0  # dwell time; for inspect, seconds spent at each point
    window: tuple[float, float] | None = None  # [earliest start, latest end], sim seconds
    time_limit: float | None = None  # max execution time before redistribution (HETERO §4.1)
    # Optional tasks (RETIRE §3.4's bingo games and recharges): a mission is achieved without
    # them; `value` is what doing one is worth (counted only when the task it `serves`, if any,
    # is done too). missions.optional holds the rules every process applies.
    optional: bool = False
    value: float = 0.0
    serves: str = ""  # an optional task this one prepares: it must end before that one starts
    parties: tuple[str, ...] = ()  # people it occupies: tasks sharing a party never overlap

    @property
    def reqno(self) -> int:
        return sum(r.count for r in self.roles)

    @property
    def reqcap(self) -> tuple[str, ...]:
        seen: dict[str, None] = {}
        for r in self.roles:
            for c in r.caps:
                seen[c] = None
        return tuple(seen)


@dataclass(frozen=True)
class Mission:
    id: str
    arena: Arena
    robot_types: dict[str, RobotType]
    robots: tuple[Robot, ...]
    tasks: tuple[Task, ...]
    boxes: tuple[Box, ...] = ()
    items: tuple[Item, ...] = ()
    name: str = ""
    description: str = ""
    zero_travel: bool = False  # all work at one place: travel costs are zero (PSPLIB import)
    source: str = ""  # file it was loaded from, for messages
    start_zone: str = ""  # zone robots start in when poses are spread ([fleet] start; --robots)

    @cached_property
    def task_by_id(self) -> dict[str, Task]:
        return {t.id: t for t in self.tasks}

    @cached_property
    def mandatory(self) -> tuple[Task, ...]:
        """The tasks the mission cannot be achieved without."""
        return tuple(t for t in self.tasks if not t.optional)

    @cached_property
    def robot_by_id(self) -> dict[str, Robot]:
        return {r.id: r for r in self.robots}

    def robot_type(self, robot_id: str) -> RobotType:
        return self.robot_types[self.robot_by_id[robot_id].type]

    @cached_property
    def _box_by_id(self) -> dict[str, Box]:
        return {b.id: b for b in self.boxes}

    @cached_property
    def _item_by_id(self) -> dict[str, Item]:
        return {i.id: i for i in self.items}

    def box(self, box_id: str) -> Box:
        """Raises KeyError for an unknown id (validation refuses missions that name one)."""
        return self._box_by_id[box_id]

    def item(self, item_id: str) -> Item:
        return self._item_by_id[item_id]

    def task_start(self, task: Task) -> Point:
        """Where a robot must be to begin `task` (Table I: 'time to reach the location')."""
        if task.location is not None:
            return task.location
        if task.type == "push" and task.object:
            return self.box(task.object).pos
        if task.type == "carry" and task.object:
            return self.item(task.object).pos
        if task.type == "inspect" and task.points:
            return task.points[0]
        if task.type == "recharge" and task.target:
            return self.arena.charger(task.target).pos
        return (0.0, 0.0)

    def task_end(self, task: Task) -> Point:
        """Where a robot is when `task` is done (a busy robot bids from here,
        docs/architecture.md §5)."""
        if task.type in ("push", "carry", "board") and task.target:
            return self.arena.zone(task.target).rect.center
        if task.type == "inspect" and task.points:
            return task.points[-1]
        return self.task_start(task)


def distance(a: Point, b: Point) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])

"""Small mission builders for world tests (built directly from missions.model, no TOML)."""

from __future__ import annotations

from missions.model import (Arena, Battery, Box, Charger, Item, Mission, Rect, Robot, RobotType,
                            Task, Zone)
from protocol.messages import Role

PUSHER = RobotType("pusher", {"push": 1.0}, speed=1.0, force=20.0, radius=0.25, mass=10.0)
GRIPPER = RobotType("gripper", {"gripper": 1.0}, speed=1.0, force=20.0, radius=0.25, mass=10.0)
CAMERA = RobotType("camera", {"camera": 1.0}, speed=1.0, force=20.0, radius=0.25, mass=10.0)
CARRIER = RobotType("carrier", {"carrier": 1.0}, speed=0.8, force=60.0, radius=0.4, mass=30.0)


def mission(robots: list[tuple[str, RobotType, tuple[float, float]]], tasks: list[Task] = (),
            boxes: list[Box] = (), items: list[Item] = (), zones: list[Zone] = (),
            chargers: list[Charger] = (), obstacles: list[Rect] = (), size=(20.0, 12.0),
            zero_travel: bool = False, mid: str = "t") -> Mission:
    types = {}
    for _, rt, _ in robots:
        types[rt.name] = rt
    return Mission(
        id=mid, arena=Arena(size[0], size[1], tuple(zones), tuple(chargers), tuple(obstacles)),
        robot_types=types,
        robots=tuple(Robot(rid, rt.name, (p[0], p[1], 0.0)) for rid, rt, p in robots),
        tasks=tuple(tasks), boxes=tuple(boxes), items=tuple(items), zero_travel=zero_travel)


def role(*caps: str, count: int = 1) -> Role:
    return Role(caps=tuple(caps), count=count)


def with_battery(rt: RobotType, **kw) -> RobotType:
    from dataclasses import replace
    return replace(rt, battery=Battery(**kw))

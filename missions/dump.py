"""Write a `Mission` as mission TOML (docs/missions.md) that loads back to an equal mission.

The TOML itself is tomli-w's (the writer of tomllib's author): tables become `[tables]`, lists
of tables `[[arrays]]`, short ones inline; this module only says what goes where.
"""

from __future__ import annotations

from typing import Any

import tomli_w

from .fleet import counted_robots, fleet_counts, object_positions
from .model import Mission, RobotType, Task


def dumps_mission(mission: Mission, comment: str = "") -> str:
    """TOML text for `mission`; `comment` lines go on top as `# ...`.

    `loads_mission(dumps_mission(m))` equals `m` except for `source`.
    """
    head = "".join(f"# {line}".rstrip() + "\n" for line in comment.splitlines())
    return head + tomli_w.dumps(mission_to_dict(mission), indent=2)


def mission_to_dict(m: Mission) -> dict[str, Any]:
    doc: dict[str, Any] = {"mission": _head(m), "arena": _arena(m),
                           "robot_types": {n: _type(rt) for n, rt in m.robot_types.items()},
                           "fleet": _fleet(m)}
    if m.boxes:
        doc["boxes"] = [{"id": b.id, "pos": list(b.pos), "size": list(b.size), "mass": b.mass,
                         "friction": b.friction} for b in m.boxes]
    if m.items:
        doc["items"] = [{"id": i.id, "pos": list(i.pos), "mass": i.mass, "radius": i.radius}
                        for i in m.items]
    doc["tasks"] = [_task(t) for t in m.tasks]
    return doc


def _head(m: Mission) -> dict[str, Any]:
    head: dict[str, Any] = {"id": m.id}
    if m.name:
        head["name"] = m.name
    if m.description:
        head["description"] = m.description
    if m.zero_travel:
        head["zero_travel"] = True
    return head


def _arena(m: Mission) -> dict[str, Any]:
    a = m.arena
    out: dict[str, Any] = {"size": [a.width, a.height]}
    if a.zones:
        out["zones"] = [{"id": z.id, "rect": _rect(z.rect)} for z in a.zones]
    if a.chargers:
        out["chargers"] = [{"id": c.id, "pos": list(c.pos), "rate": c.rate} for c in a.chargers]
    if a.obstacles:
        out["obstacles"] = [{"rect": _rect(r)} for r in a.obstacles]
    return out


def _rect(r: Any) -> list[float]:
    return [r.xmin, r.ymin, r.xmax, r.ymax]


def _type(rt: RobotType) -> dict[str, Any]:
    b = rt.battery
    return {"capabilities": dict(rt.capabilities), "speed": rt.speed, "force": rt.force,
            "radius": rt.radius, "mass": rt.mass,
            "battery": {"capacity": b.capacity, "move": b.move, "work": b.work, "idle": b.idle,
                        "charge": b.charge}}


def _fleet(m: Mission) -> dict[str, Any]:
    """Counts per type when they reproduce the robots exactly, else the explicit list."""
    out: dict[str, Any] = {"start": m.start_zone} if m.start_zone else {}
    counts = fleet_counts(m)
    region = m.arena.zone(m.start_zone).rect if m.start_zone else None
    if list(m.robots) == counted_robots(counts, m.arena, region, object_positions(m)):
        out.update(counts)
    else:
        out["robots"] = [{"id": r.id, "type": r.type, "pose": list(r.pose)} for r in m.robots]
    return out


def _task(t: Task) -> dict[str, Any]:
    out: dict[str, Any] = {"id": t.id, "type": t.type}
    if len(t.roles) == 1:
        out["reqcap"] = list(t.roles[0].caps)
        out["reqno"] = t.roles[0].count
    else:
        out["roles"] = [{"caps": list(r.caps), "count": r.count} for r in t.roles]
    if t.deps:
        out["deps"] = list(t.deps)
    if t.location is not None:
        out["location"] = list(t.location)
    for attr in ("object", "target"):
        if getattr(t, attr):
            out[attr] = getattr(t, attr)
    if t.points:
        out["points"] = [list(p) for p in t.points]
    if t.duration:
        out["duration"] = t.duration
    if t.window is not None:
        out["window"] = list(t.window)
    if t.time_limit is not None:
        out["time_limit"] = t.time_limit
    if t.optional:
        out["optional"] = True
    if t.value:
        out["value"] = t.value
    if t.serves:
        out["serves"] = t.serves
    if t.parties:
        out["parties"] = list(t.parties)
    return out

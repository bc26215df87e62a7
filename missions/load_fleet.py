"""Structural reading of [robot_types.<name>] and [fleet] (docs/missions.md, "Robots")."""

from __future__ import annotations

from typing import Any

from protocol.keys import valid_id

from . import schema as k
from .checking import Context, names
from .fleet import counted_robots, spread_poses
from .model import Arena, Battery, Point, Robot, RobotType
from .schema import Problems, Table, show

RESERVED = ("robots", "start")  # keys of [fleet] that are not type counts


def read_types(data: dict[str, Any] | None, problems: Problems, ctx: Context
               ) -> dict[str, RobotType]:
    if data is None:
        ctx.fleet_ok = False
        return {}
    out: dict[str, RobotType] = {}
    for name, body in data.items():
        where = f"robot_types.{name}"
        if not valid_id(name) or name in RESERVED:
            problems.add(where, f"invalid robot type name {name!r}: use an id of A-Z a-z 0-9 _ . -"
                                f" other than {' or '.join(RESERVED)}")
            ctx.fleet_ok = False
            continue
        if not isinstance(body, dict):
            problems.add(where, f"expected a table [robot_types.{name}], got {show(body)}")
            ctx.fleet_ok = False
            continue
        out[name] = _type(name, Table(body, where, problems), ctx)
    return out


def _type(name: str, t: Table, ctx: Context) -> RobotType:
    d = RobotType(name, {})
    caps = _capabilities(t)
    force = t.get("force", k.number, d.force)
    if t.failed:
        # Feasibility depends on capabilities and force; a default standing in for a broken
        # value would only produce misleading follow-up problems.
        ctx.broken_types.add(name)
        ctx.fleet_ok = False
    fields = {a: t.get(a, k.number, getattr(d, a)) for a in ("speed", "radius", "mass")}
    battery = _battery(t)
    t.done()
    return RobotType(name, caps, force=force, battery=battery, **fields)


def _capabilities(t: Table) -> dict[str, float]:
    data = t.get("capabilities", k.table,
                 expected="capabilities = {name = rating in [0, 1], ...}")
    out: dict[str, float] = {}
    for cap, rating in (data or {}).items():
        where = f"{t.where}.capabilities.{cap}"
        if not valid_id(cap):
            t.failed = True
            t.problems.add(where, f"invalid capability name {cap!r}: use A-Z a-z 0-9 _ . -")
        elif isinstance(rating, bool) or not isinstance(rating, (int, float)):
            t.failed = True
            t.problems.add(where, f"expected a rating in [0, 1], got {show(rating)}")
        else:
            out[cap] = float(rating)
    return out


def _battery(t: Table) -> Battery:
    d = Battery()
    data = t.get("battery", k.table, None)
    if data is None:
        return d
    b = Table(data, f"{t.where}.battery", t.problems)
    fields = {a: b.get(a, k.number, getattr(d, a))
              for a in ("capacity", "move", "work", "idle", "charge")}
    b.done()
    t.failed = t.failed or b.failed
    return Battery(**fields)


# --------------------------------------------------------------------------------------------


def read_fleet(data: dict[str, Any] | None, types: dict[str, RobotType], arena: Arena,
               avoid: list[Point], problems: Problems, ctx: Context) -> tuple[list[Robot], str]:
    """Robots from counts per type (named r1..rN in robot_types order) or [[fleet.robots]]."""
    if data is None:
        ctx.fleet_ok = False
        return [], ""
    t = Table(data, "fleet", problems)
    start = t.get("start", k.ident, "")
    entries = t.get("robots", k.tables, None)
    counts = _counts(t, data, types)
    zones = {z.id: z.rect for z in arena.zones}
    if start and start not in zones:
        t.fail("start", f"unknown zone '{start}' (defined: {names(zones)})")
        start = ""
    if entries is not None and counts:
        t.fail("robots", "give either counts per type (gripper = 3) or [[fleet.robots]], not both")
    t.done()
    region = zones.get(start)
    if entries is not None:
        robots = _listed(entries, region, arena, avoid, problems, ctx)
    else:
        robots = _counted(counts, types, region, arena, avoid, ctx)
    if t.failed:
        ctx.fleet_ok = False
    return robots, start


def _counts(t: Table, data: dict[str, Any], types: dict[str, RobotType]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for key, value in data.items():
        if key in RESERVED:
            continue
        t.asked.append(key)
        if key not in types:
            t.fail(key, f"unknown robot type '{key}' (defined: {names(types)}); [fleet] holds "
                        "counts per type, start, or [[fleet.robots]]")
        elif isinstance(value, bool) or not isinstance(value, int) or value < 0:
            t.fail(key, f"expected a robot count (integer >= 0), got {show(value)}")
        else:
            counts[key] = value
    return counts


def _counted(counts: dict[str, int], types: dict[str, RobotType], region: Any, arena: Arena,
             avoid: list[Point], ctx: Context) -> list[Robot]:
    ordered = {name: counts[name] for name in types if name in counts}
    robots = counted_robots(ordered, arena, region, avoid)
    ctx.labels["fleet.robots"] = [f"fleet.{r.type} (robot '{r.id}')" for r in robots]
    return robots


def _listed(entries: list[dict[str, Any]], region: Any, arena: Arena, avoid: list[Point],
            problems: Problems, ctx: Context) -> list[Robot]:
    spread = spread_poses(arena, len(entries), region, avoid)
    robots: list[Robot] = []
    labels: list[str] = []
    for i, data in enumerate(entries):
        ident = data.get("id")
        where = f"fleet.robots[{i}]" + (f" (id '{ident}')" if isinstance(ident, str) else "")
        t = Table(data, where, problems)
        rid, rtype = t.get("id", k.ident), t.get("type", k.ident)
        pose = t.get("pose", k.pose, spread[i])
        t.done()
        if t.failed:
            ctx.fleet_ok = False
        if rid is not None and rtype is not None:
            robots.append(Robot(rid, rtype, pose))
            labels.append(where)
    ctx.labels["fleet.robots"] = labels
    return robots

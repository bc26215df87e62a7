"""Load a mission TOML file (docs/missions.md) into a `Mission`, or report every problem in it.

Two passes: the structural pass below reads each table with `schema.Table` (types, required
fields, unknown keys); whatever could be built then goes through the meaning checks of
`missions.validate` (references, geometry, cycles, feasibility), labelled as the file is written.
All problems of both passes are raised together in one `MissionError`.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from . import schema as k
from .checking import Context
from .errors import MissionError, Problem
from .load_fleet import read_fleet, read_types
from .load_tasks import read_task
from .model import Arena, Box, Charger, Item, Mission, Rect, Robot, RobotType, Task, Zone
from .schema import Problems, Table
from .validate import validate_mission

TOP_KEYS = ("mission", "arena", "robot_types", "fleet", "boxes", "items", "tasks")


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file.

    Raises MissionError (every problem, each naming the file and the field) for a missing,
    unreadable or non-UTF-8 file, a TOML syntax error, or any structural or meaning problem.
    """
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionError([Problem(name, "file", "no such file")]) from None
    except IsADirectoryError:
        raise MissionError([Problem(name, "file", "is a directory, expected a .toml file")]
                           ) from None
    except PermissionError:
        raise MissionError([Problem(name, "file", "permission denied")]) from None
    except UnicodeDecodeError as exc:
        raise MissionError([Problem(name, "file", f"not UTF-8 text ({exc.reason} at byte "
                                                   f"{exc.start})")]) from None
    except OSError as exc:
        raise MissionError([Problem(name, "file", f"cannot read: {exc.strerror or exc}")]) from None
    return loads_mission(text, source=name)


def loads_mission(text: str, source: str = "<string>") -> Mission:
    """Parse and validate mission TOML text; `source` names it in messages and `Mission.source`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MissionError([_syntax_problem(source, str(exc))]) from None
    problems = Problems(source)
    mission, ctx = _Reader(doc, problems).read()
    problems.items.extend(validate_mission(mission, ctx))
    if problems.items:
        raise MissionError(problems.items)
    return mission


def _syntax_problem(source: str, text: str) -> Problem:
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", text)
    if m:
        return Problem(source, f"line {m.group(1)}, column {m.group(2)}",
                       f"TOML syntax error: {text[:m.start()]}")
    m = re.search(r"\s*\(at end of document\)$", text)
    where = "end of file" if m else "TOML"
    return Problem(source, where, f"TOML syntax error: {text[:m.start()] if m else text}")


def _label(section: str, index: int, data: dict[str, Any]) -> str:
    ident = data.get("id")
    return f"{section}[{index}] (id '{ident}')" if isinstance(ident, str) else f"{section}[{index}]"


class _Reader:
    """The structural pass: builds what it can, records what it cannot."""

    def __init__(self, doc: dict[str, Any], problems: Problems):
        self.doc = doc
        self.p = problems
        self.ctx = Context(file=problems.file)

    def read(self) -> tuple[Mission, Context]:
        top = Table(self.doc, "", self.p)
        head = self._mission(top.get("mission", k.table, expected="a [mission] table"))
        arena = self._arena(top.get("arena", k.table, expected="an [arena] table with size"))
        types = self._types(top.get("robot_types", k.table,
                                    expected="a [robot_types.<name>] table per robot type"))
        boxes = self._list(top, "boxes", self._box)
        items = self._list(top, "items", self._item)
        tasks = self._list(top, "tasks", self._task)
        fleet = top.get("fleet", k.table, expected="a [fleet] table (counts per type or "
                                                   "[[fleet.robots]])")
        robots, start = self._fleet(fleet, types, arena, boxes, items)
        top.done()
        mission = Mission(
            id=head.get("id") or "mission", arena=arena, robot_types=types,
            robots=tuple(robots), tasks=tuple(tasks), boxes=tuple(boxes), items=tuple(items),
            name=head.get("name", ""), description=head.get("description", ""),
            zero_travel=head.get("zero_travel", False), source=self.p.file, start_zone=start)
        return mission, self.ctx

    # -- sections ---------------------------------------------------------------------------

    def _mission(self, data: dict[str, Any] | None) -> dict[str, Any]:
        if data is None:
            return {}
        t = Table(data, "mission", self.p)
        out = {"id": t.get("id", k.ident), "name": t.get("name", k.string, ""),
               "description": t.get("description", k.string, ""),
               "zero_travel": t.get("zero_travel", k.boolean, False)}
        t.done()
        return {key: v for key, v in out.items() if v is not None}

    def _arena(self, data: dict[str, Any] | None) -> Arena:
        if data is None:
            self.ctx.arena_ok = False
            return Arena(width=0.0, height=0.0)
        t = Table(data, "arena", self.p)
        size = t.get("size", k.size)
        zones = self._list(t, "zones", self._zone, "arena.zones")
        chargers = self._list(t, "chargers", self._charger, "arena.chargers")
        obstacles = self._list(t, "obstacles", self._obstacle, "arena.obstacles")
        t.done()
        if size is None:
            self.ctx.arena_ok = False
            size = (0.0, 0.0)
        return Arena(size[0], size[1], tuple(zones), tuple(chargers), tuple(obstacles))

    def _list(self, parent: Table, key: str, build: Any, section: str | None = None) -> list:
        section = section or key
        entries = parent.get(key, k.tables, [])
        labels: list[str] = []
        built: list[Any] = []
        for i, data in enumerate(entries or []):
            t = Table(data, _label(section, i, data), self.p)
            obj = build(t, len(built))
            t.done()
            if obj is not None:
                if t.failed:
                    self.ctx.broken.add((section, len(built)))
                labels.append(t.where)
                built.append(obj)
        self.ctx.labels[section] = labels
        return built

    def _zone(self, t: Table, _: int) -> Zone | None:
        ident, r = t.get("id", k.ident), t.get("rect", k.rect)
        return Zone(ident, Rect(*r)) if ident and r else None

    def _charger(self, t: Table, _: int) -> Charger | None:
        ident, pos = t.get("id", k.ident), t.get("pos", k.point)
        rate = t.get("rate", k.number, 0.0)
        return Charger(ident, pos, rate) if ident and pos else None

    def _obstacle(self, t: Table, _: int) -> Rect | None:
        r = t.get("rect", k.rect)
        return Rect(*r) if r else None

    def _box(self, t: Table, _: int) -> Box | None:
        ident, pos = t.get("id", k.ident), t.get("pos", k.point)
        d = Box("x", (0.0, 0.0))
        size = t.get("size", k.size, d.size)
        mass, friction = t.get("mass", k.number, d.mass), t.get("friction", k.number, d.friction)
        return Box(ident, pos, size, mass, friction) if ident and pos else None

    def _item(self, t: Table, _: int) -> Item | None:
        ident, pos = t.get("id", k.ident), t.get("pos", k.point)
        d = Item("x", (0.0, 0.0))
        mass, radius = t.get("mass", k.number, d.mass), t.get("radius", k.number, d.radius)
        return Item(ident, pos, mass, radius) if ident and pos else None

    def _task(self, t: Table, index: int) -> Task | None:
        return read_task(t, index, self.ctx)

    def _types(self, data: dict[str, Any] | None) -> dict[str, RobotType]:
        return read_types(data, self.p, self.ctx)

    def _fleet(self, data: dict[str, Any] | None, types: dict[str, RobotType], arena: Arena,
               boxes: list[Box], items: list[Item]) -> tuple[list[Robot], str]:
        return read_fleet(data, types, arena, [b.pos for b in boxes] + [i.pos for i in items],
                          self.p, self.ctx)

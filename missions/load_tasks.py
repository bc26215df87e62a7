"""Structural reading of one [[tasks]] entry (docs/missions.md, "Tasks")."""

from __future__ import annotations

from typing import Any

from protocol.messages import Role

from . import schema as k
from .checking import Context
from .model import TASK_TYPES, Task
from .schema import Table

ROLES_HELP = "roles = [{caps = [...], count = k}, ...] or reqcap = [...] with reqno = k"


def read_task(t: Table, index: int, ctx: Context) -> Task | None:
    """The task in table `t` (index `index` among the built tasks), or None without a usable id."""
    ident = t.get("id", k.ident)
    ttype = t.get("type", k.string, expected="a task type (" + ", ".join(TASK_TYPES) + ")")
    if ttype is not None and ttype not in TASK_TYPES:
        t.fail("type", f"unknown task type '{ttype}': expected one of {', '.join(TASK_TYPES)}")
        ttype = None
    roles = _roles(t, index, ctx)
    fields: dict[str, Any] = {
        "deps": t.get("deps", k.idents, ()),
        "location": t.get("location", k.point, None),
        "object": t.get("object", k.ident, ""),
        "target": t.get("target", k.ident, ""),
        "points": t.get("points", k.points, ()),
        "duration": t.get("duration", k.number, 0.0),
        "window": t.get("window", k.window, None),
        "time_limit": t.get("time_limit", k.number, None),
        "optional": t.get("optional", k.boolean, False),
        "value": t.get("value", k.number, 0.0),
        "serves": t.get("serves", k.ident, ""),
        "parties": t.get("parties", k.idents, ()),
    }
    if ident is None:
        return None
    return Task(id=ident, type=ttype or "dwell", roles=roles, **fields)


def _roles(t: Table, index: int, ctx: Context) -> tuple[Role, ...]:
    long_form = t.has("roles")
    short_form = t.has("reqcap") or t.has("reqno")
    if long_form and short_form:
        t.asked.extend(("reqcap", "reqno"))
        t.fail("roles", "give either roles = [...] or the short form reqcap/reqno, not both")
        return ()
    if short_form:
        ctx.short_form.add(index)
        caps = t.get("reqcap", k.idents, expected="reqcap = [capability, ...] ([] = any robot)")
        count = t.get("reqno", k.integer, 1)
        return (Role(caps=caps, count=count),) if caps is not None and count is not None else ()
    if not long_form:
        t.fail("roles", f"missing required field: expected {ROLES_HELP}")
        return ()
    entries = t.get("roles", k.tables, expected=ROLES_HELP)
    roles = []
    for j, data in enumerate(entries or []):
        rt = Table(data, f"{t.where}.roles[{j}]", t.problems)
        caps = rt.get("caps", k.idents, expected="caps = [capability, ...] ([] = any robot)")
        count = rt.get("count", k.integer, 1)
        rt.done()
        if rt.failed:
            t.failed = True
        elif caps is not None:
            roles.append(Role(caps=caps, count=count))
    return tuple(roles)

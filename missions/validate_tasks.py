"""Meaning checks on the tasks: relinfo per type, the dependency DAG, and fleet feasibility.

Feasibility follows the paper's executability rule (DPTSS §IV-A: a task is executable when enough
suitable robots exist): every role needs `count` robots holding all its capabilities, and since a
robot fills only one role of a task, a multi-role task needs a matching of robots to role slots
(networkx Hopcroft-Karp) as large as its reqno.

networkx is imported only where it is needed: to explain a dependency cycle (graphlib finds
there is one) and to match roles that draw on the same robots. Every robot process loads and
checks its mission, and importing networkx cost each of them 0.1-0.2 s of CPU.
"""

from __future__ import annotations

import graphlib

from protocol.keys import valid_id

from .checking import Checker, names
from .model import Robot, Task

GRAVITY = 9.81  # m/s^2: a box's friction force is mass * GRAVITY * friction (model.Box)
MAX_ROLE_COUNT = 1000  # protocol.messages.Role.count bound
MAX_ROLE_CAPS = 16  # protocol.messages.Role.caps bound

# Which relinfo fields each task type uses; a field given to any other type is an error, since
# a value nobody reads is almost always a mistake (a dwell with a target zone, say).
USED_BY = {
    "object": ("push", "carry"),
    "target": ("push", "carry", "recharge", "board"),
    "points": ("inspect",),
    "duration": ("dwell", "inspect"),
}
TARGET_KIND = {"push": "zone", "carry": "zone", "board": "zone", "recharge": "charger"}
OBJECT_KIND = {"push": "box", "carry": "item"}


def check_tasks(c: Checker) -> None:
    if not c.m.tasks:
        c.add("tasks", "the mission has no tasks: add at least one [[tasks]] entry")
    for i, t in enumerate(c.m.tasks):
        if ("tasks", i) not in c.ctx.broken:
            _check_task(c, i, t)


def _where(c: Checker, i: int, t: Task) -> str:
    return c.ctx.label("tasks", i, t.id)


def _given(t: Task) -> dict[str, bool]:
    return {"object": bool(t.object), "target": bool(t.target), "points": bool(t.points),
            "duration": t.duration != 0.0}


def _check_task(c: Checker, i: int, t: Task) -> None:
    w = _where(c, i, t)
    if t.type not in ("push", "carry", "inspect", "dwell", "recharge", "board"):
        c.add(w + ".type", f"unknown task type '{t.type}': expected one of "
                           "push, carry, inspect, dwell, recharge, board")
        return
    _check_roles(c, i, t)
    given = _given(t)
    for name, types in USED_BY.items():
        if given[name] and t.type not in types:
            c.add(f"{w}.{name}", f"'{name}' is not used by {t.type} tasks "
                                 f"(only by {', '.join(types)}): remove it")
    _check_refs(c, w, t)
    if t.location is not None:
        c.inside(w + ".location", t.location)
    for k, p in enumerate(t.points):
        c.inside(f"{w}.points[{k}]", p)
    if t.type == "inspect" and not t.points:
        c.add(w + ".points", "an inspect task needs points = [[x, y], ...] to visit")
    if t.duration < 0:
        c.add(w + ".duration", f"expected a duration >= 0 seconds, got {t.duration:g}")
    elif t.type == "dwell" and t.duration <= 0:
        c.add(w + ".duration", "a dwell task needs duration > 0 (seconds to stay at its place)")
    _check_times(c, w, t)
    _check_optional(c, w, t)


def _check_roles(c: Checker, i: int, t: Task) -> None:
    w = _where(c, i, t)
    short = i in c.ctx.short_form
    if not t.roles:
        c.add(w + ".roles", "a task needs at least one role: roles = [{caps = [...], count = k}] "
                            "or reqcap = [...] with reqno = k")
        return
    if t.type == "board" and (len(t.roles) != 2 or any(r.count != 1 for r in t.roles)):
        c.add(w + ".roles", "a board task needs exactly two roles of count 1: "
                            "roles[0] the carrier, roles[1] the robot that rides it")
    for k, r in enumerate(t.roles):
        rw = f"{w}.reqno" if short else f"{w}.roles[{k}].count"
        if not 1 <= r.count <= MAX_ROLE_COUNT:
            c.add(rw, f"expected a robot count in 1..{MAX_ROLE_COUNT}, got {r.count}")
        cw = f"{w}.reqcap" if short else f"{w}.roles[{k}].caps"
        if len(r.caps) > MAX_ROLE_CAPS:
            c.add(cw, f"at most {MAX_ROLE_CAPS} capabilities per role, got {len(r.caps)}")
        bad = [cap for cap in r.caps if not valid_id(cap)]
        if bad:
            c.add(cw, f"invalid capability name(s) {', '.join(map(repr, bad))}")


def _check_refs(c: Checker, w: str, t: Task) -> None:
    m = c.m
    pools = {"zone": [z.id for z in m.arena.zones], "charger": [ch.id for ch in m.arena.chargers],
             "box": [b.id for b in m.boxes], "item": [it.id for it in m.items]}
    for attr, kinds in (("object", OBJECT_KIND), ("target", TARGET_KIND)):
        kind = kinds.get(t.type)
        if kind is None:
            continue
        value = getattr(t, attr)
        if not value:
            c.add(f"{w}.{attr}", f"a {t.type} task needs {attr} = the id of a {kind} "
                                 f"(defined: {names(pools[kind])})")
        elif value not in pools[kind]:
            c.add(f"{w}.{attr}", f"unknown {kind} '{value}' (defined: {names(pools[kind])})")


def _check_times(c: Checker, w: str, t: Task) -> None:
    if t.window is not None:
        lo, hi = t.window
        if lo < 0:
            c.add(w + ".window", f"expected earliest >= 0 sim seconds, got {lo:g}")
        if lo > hi:
            c.add(w + ".window", f"earliest {lo:g} is after latest {hi:g}: "
                                 "expected window = [earliest, latest] with earliest <= latest")
        elif t.type == "dwell" and hi - lo < t.duration:
            c.add(w + ".window", f"the window [{lo:g}, {hi:g}] is shorter than the task's "
                                 f"duration {t.duration:g}")
    if t.time_limit is not None and t.time_limit <= 0:
        c.add(w + ".time_limit", f"expected a time limit > 0 seconds, got {t.time_limit:g}")


def _check_optional(c: Checker, w: str, t: Task) -> None:
    """RETIRE §3.4's optional activities: a value only on what may be skipped; `serves` names
    another optional task (a reminder serves its game: worth nothing if the game is skipped)."""
    if t.value < 0:
        c.add(w + ".value", f"expected a value >= 0, got {t.value:g}")
    elif t.value and not t.optional:
        c.add(w + ".value", "only an optional task has a value (a mandatory one is always "
                            "done): add optional = true or remove value")
    if not t.serves:
        return
    served = c.m.task_by_id.get(t.serves)
    if not t.optional:
        c.add(w + ".serves", "only an optional task serves another: add optional = true")
    elif t.serves == t.id:
        c.add(w + ".serves", f"task '{t.id}' serves itself")
    elif served is None:
        c.add(w + ".serves", f"unknown task '{t.serves}': no task has that id")
    elif t.serves in t.deps:
        c.add(w + ".serves", f"'{t.serves}' is also a dependency: it must end before "
                             f"'{t.id}' starts, and serves says the opposite")


# --------------------------------------------------------------------------------------------


def check_dag(c: Checker) -> None:
    """Unknown and self dependencies, then every cycle (one per strongly connected component)."""
    ids = {t.id for t in c.m.tasks}
    preds: dict[str, dict[str, None]] = {}  # (dicts: the file's order, for the messages)
    index: dict[str, int] = {}
    for i, t in enumerate(c.m.tasks):
        index.setdefault(t.id, i)
        mine = preds.setdefault(t.id, {})
        for d in t.deps:
            if d == t.id:
                c.add(_where(c, i, t) + ".deps", f"task '{t.id}' depends on itself")
            elif d not in ids:
                c.add(_where(c, i, t) + ".deps", f"unknown dependency '{d}': no task has that id")
            else:
                mine[d] = None
                if not t.optional and c.m.task_by_id[d].optional:
                    c.add(_where(c, i, t) + ".deps", f"depends on the optional task '{d}', "
                          "which may be skipped: make this task optional too")
    try:
        graphlib.TopologicalSorter(preds).prepare()
        return
    except graphlib.CycleError:
        pass
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(preds)
    g.add_edges_from((d, t) for t, ds in preds.items() for d in ds)
    for comp in nx.strongly_connected_components(g):
        if len(comp) < 2:
            continue
        cycle = [u for u, _ in nx.find_cycle(g.subgraph(comp))]
        start = min(range(len(cycle)), key=lambda k: index[cycle[k]])
        cycle = cycle[start:] + cycle[:start]  # begin at the task written first in the file
        first = index[cycle[0]]
        c.add(_where(c, first, c.m.tasks[first]) + ".deps",
              "dependency cycle: " + " -> ".join(reversed(cycle + cycle[:1]))
              + " (each task waits for the next): remove one of these dependencies")


# --------------------------------------------------------------------------------------------


def check_fleet(c: Checker) -> None:
    """Can the fleet staff every task? Names the missing capability or the shortfall."""
    have: dict[str, int] = {}
    for r in c.m.robots:
        rt = c.m.robot_types.get(r.type)
        for cap in (rt.capabilities if rt else {}):
            if rt.has(cap):
                have[cap] = have.get(cap, 0) + 1
    cache: dict[tuple[str, ...], list[Robot]] = {}
    for i, t in enumerate(c.m.tasks):
        if ("tasks", i) in c.ctx.broken or not t.roles:
            continue
        capable = [_capable(c, r.caps, cache) for r in t.roles]
        if _check_role_counts(c, i, t, capable, have):
            _check_total(c, i, t, capable)
            if t.type == "push":
                _check_force(c, i, t, capable)


def _capable(c: Checker, caps: tuple[str, ...], cache: dict[tuple[str, ...], list[Robot]]
             ) -> list[Robot]:
    if caps not in cache:
        types = {n for n, rt in c.m.robot_types.items() if rt.has_all(caps)}
        cache[caps] = [r for r in c.m.robots if r.type in types]
    return cache[caps]


def _check_role_counts(c: Checker, i: int, t: Task, capable: list[list[Robot]],
                       have: dict[str, int]) -> bool:
    w = _where(c, i, t)
    short = i in c.ctx.short_form
    ok = all(1 <= r.count <= MAX_ROLE_COUNT for r in t.roles)  # else reported by _check_roles
    for k, (role, robots) in enumerate(zip(t.roles, capable)):
        rw = f"{w}.reqcap" if short else f"{w}.roles[{k}].caps"
        missing = [cap for cap in role.caps if cap not in have]
        if missing:
            c.add(rw, f"no robot in the fleet has capability {', '.join(map(repr, missing))} "
                      f"(the fleet has: {names(sorted(have))})")
            ok = False
        elif not robots:
            c.add(rw, f"no robot in the fleet has all of {list(role.caps)} together "
                      "(a role's robots must each have every capability listed)")
            ok = False
        elif len(robots) < role.count:
            where = f"{w}.reqno" if short else f"{w}.roles[{k}].count"
            c.add(where, f"needs {role.count} robots with {list(role.caps)} but the fleet has "
                         f"only {len(robots)} ({', '.join(r.id for r in robots)})")
            ok = False
    return ok


def _check_total(c: Checker, i: int, t: Task, capable: list[list[Robot]]) -> None:
    if len(t.roles) < 2:
        return
    sets = [frozenset(r.id for r in robots) for robots in capable]
    union = frozenset().union(*sets)
    if sum(len(s) for s in sets) == len(union):
        return  # roles draw on disjoint robots: the per-role counts already decide
    import networkx as nx
    from networkx.algorithms import bipartite

    g = nx.Graph()
    slots = [("slot", k, j) for k, role in enumerate(t.roles) for j in range(role.count)]
    g.add_nodes_from(slots)
    g.add_nodes_from(("robot", rid) for rid in union)
    for slot in slots:
        g.add_edges_from((slot, ("robot", rid)) for rid in sets[slot[1]])
    matched = len(bipartite.hopcroft_karp_matching(g, top_nodes=slots)) // 2
    if matched < t.reqno:
        w = _where(c, i, t)
        where = f"{w}.reqno" if i in c.ctx.short_form else f"{w}.roles"
        c.add(where, f"needs {t.reqno} robots in total, but at most {matched} distinct robots "
                     "can fill its roles at once (a robot fills only one role of a task)")


def _check_force(c: Checker, i: int, t: Task, capable: list[list[Robot]]) -> None:
    box = next((b for b in c.m.boxes if b.id == t.object), None)
    if box is None:
        return
    need = box.mass * GRAVITY * box.friction
    pool = {r.id: c.m.robot_types[r.type].force for robots in capable for r in robots}
    best = sum(sorted(pool.values(), reverse=True)[:t.reqno])
    if best < need:
        w = _where(c, i, t)
        where = f"{w}.reqno" if i in c.ctx.short_form else f"{w}.roles"
        c.add(where, f"box '{box.id}' needs {need:.1f} N to move (mass {box.mass:g} kg x "
                     f"{GRAVITY} x friction {box.friction:g}) but the {t.reqno} strongest capable "
                     f"robots push only {best:.1f} N: raise the robot count or lower the box's "
                     "mass/friction")

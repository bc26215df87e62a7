"""Random missions for tests and benchmarks: valid by construction, identical for one seed.

`random_mission` mixes task types over a random DAG (each task depends on up to three earlier
ones) with a fleet of three robot types whose capabilities overlap the way the paper's missions
do (DPTSS §V: grippers carry, cameras inspect, everyone pushes). `warehouse_like` is DPTSS
Fig. 1: items scattered over the arena, each picked up and delivered to the centre.
`survey_mission` is the survey's §3 scenario (SURVEY in docs/references.md): robots of three
capability groups converging on a few subtasks.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

from protocol.messages import Role

from .fleet import counted_robots
from .model import Arena, Battery, Box, Charger, Item, Mission, Rect, Robot, RobotType, Task, \
    Zone
from .validate import check_mission
from .validate_tasks import GRAVITY

KINDS = ("push", "carry", "inspect", "dwell")
ALL_KINDS = ("push", "carry", "inspect", "dwell", "recharge", "board")

TYPES = {
    "gripper": RobotType("gripper", {"grip": 1.0, "push": 0.8}, speed=0.8, force=25.0),
    "pusher": RobotType("pusher", {"push": 1.0}, speed=0.6, force=30.0, radius=0.3, mass=15.0),
    "scout": RobotType("scout", {"camera": 1.0, "push": 0.4}, speed=1.0, force=15.0,
                       radius=0.2, mass=6.0),
}
NEEDS = {"push": "push", "carry": "grip", "inspect": "camera", "dwell": "push",
         "recharge": "push", "board": "camera"}  # a capability each kind cannot do without


def _role(caps: tuple[str, ...], count: int) -> Role:
    return Role(caps=caps, count=count)


def _type_counts(n_robots: int) -> dict[str, int]:
    """Robots dealt to gripper, pusher, scout in turn (r1 gripper, r2 pusher, r3 scout, ...)."""
    names = list(TYPES)
    return {t: len(range(i, n_robots, len(names))) for i, t in enumerate(names)
            if len(range(i, n_robots, len(names)))}


class _Gen:
    def __init__(self, rng: random.Random, arena: Arena, counts: dict[str, int], max_reqno: int):
        self.rng, self.arena, self.counts, self.max_reqno = rng, arena, counts, max_reqno
        self.boxes: list[Box] = []
        self.items: list[Item] = []

    def capable(self, cap: str) -> list[str]:
        return [t for t in self.counts if TYPES[t].has(cap)]

    def how_many(self, cap: str, bias_one: bool = False) -> int:
        avail = sum(self.counts[t] for t in self.capable(cap))
        top = max(1, min(self.max_reqno, avail))
        if bias_one and self.rng.random() < 0.7:
            return 1
        return self.rng.randint(1, top)

    def spot(self) -> tuple[float, float]:
        w, h = self.arena.width, self.arena.height
        return (round(self.rng.uniform(1.0, w - 1.0), 2), round(self.rng.uniform(1.0, h - 1.0), 2))

    def zone(self) -> str:
        return self.rng.choice(self.arena.zones).id

    def task(self, tid: str, kind: str, deps: tuple[str, ...]) -> Task:
        if kind == "push":
            k = self.how_many("push")
            weakest = min(TYPES[t].force for t in self.capable("push"))
            friction = 0.5
            mass = round(0.8 * k * weakest / (GRAVITY * friction), 2)  # any k pushers suffice
            self.boxes.append(Box(f"box-{tid}", self.spot(), (0.6, 0.6), mass, friction))
            return Task(tid, "push", (_role(("push",), k),), deps, object=f"box-{tid}",
                        target=self.zone())
        if kind == "carry":
            self.items.append(Item(f"item-{tid}", self.spot()))
            return Task(tid, "carry", (_role(("grip",), self.how_many("grip", True)),), deps,
                        object=f"item-{tid}", target=self.zone())
        if kind == "inspect":
            pts = tuple(self.spot() for _ in range(self.rng.randint(1, 3)))
            return Task(tid, "inspect", (_role(("camera",), self.how_many("camera", True)),), deps,
                        points=pts, duration=float(self.rng.randint(1, 3)))
        if kind == "recharge":
            return Task(tid, "recharge", (_role((), 1),), deps,
                        target=self.rng.choice(self.arena.chargers).id)
        if kind == "board":
            return Task(tid, "board", (_role(("grip",), 1), _role(("camera",), 1)), deps,
                        target=self.zone())
        return self.dwell(tid, deps)

    def dwell(self, tid: str, deps: tuple[str, ...]) -> Task:
        caps = sorted({c for t in self.counts for c in TYPES[t].capabilities})
        if {"grip", "camera"} <= set(caps) and self.rng.random() < 0.25:
            # Two roles drawn from disjoint types: a gripper crew and a camera.
            roles = (_role(("grip",), self.how_many("grip", True)), _role(("camera",), 1))
        else:
            cap = self.rng.choice(caps)
            roles = (_role((cap,), self.how_many(cap)),)
        return Task(tid, "dwell", roles, deps, location=self.spot(),
                    duration=float(self.rng.randint(2, 10)))


def arena_for(robots: int) -> tuple[float, float]:
    """The default arena for `robots`: 20 x 20 m up to 30 robots, then the same floor per robot
    (13 m² each; 100 robots in 20 x 20 m are a jam, and 1000 do not fit at all)."""
    side = round(20.0 * max(1.0, (robots / 30.0) ** 0.5), 1)
    return (side, side)


def random_mission(n_tasks: int, n_robots: int, *, seed: int, kinds: Sequence[str] = KINDS,
                   arena: tuple[float, float] | None = None, max_reqno: int = 3) -> Mission:
    """A valid random mission: `n_tasks` tasks of `kinds` over a random DAG, `n_robots` robots,
    in `arena` (width, height; default `arena_for(n_robots)`).

    Kinds the fleet cannot do (e.g. inspect without a scout when n_robots < 3) are left out;
    raises ValueError when none remains or an argument is out of range.
    """
    if n_tasks < 1 or n_robots < 1 or max_reqno < 1:
        raise ValueError("n_tasks, n_robots and max_reqno must be at least 1")
    unknown = set(kinds) - set(ALL_KINDS)
    if unknown:
        raise ValueError(f"unknown task kinds {sorted(unknown)}: use {', '.join(ALL_KINDS)}")
    rng = random.Random(seed)
    counts = _type_counts(n_robots)
    present = {c for t in counts for c in TYPES[t].capabilities}
    usable = [k for k in kinds if NEEDS[k] in present and (k != "board" or "grip" in present)]
    if not usable:
        raise ValueError(f"no task kind of {list(kinds)} is possible with {n_robots} robots")
    w, h = arena or arena_for(n_robots)
    zones = (Zone("depot", Rect(w / 2 - 1, h / 2 - 1, w / 2 + 1, h / 2 + 1)),
             Zone("west", Rect(0.0, h / 2 - 1, 1.5, h / 2 + 1)),
             Zone("east", Rect(w - 1.5, h / 2 - 1, w, h / 2 + 1)))
    chargers = (Charger("dock", (1.0, 1.0), 50.0),)
    gen = _Gen(rng, Arena(w, h, zones, chargers), counts, max_reqno)
    tasks: list[Task] = []
    for i in range(n_tasks):
        ndeps = min(i, rng.choice((0, 0, 1, 1, 2, 3)))
        deps = tuple(sorted(rng.sample([t.id for t in tasks], ndeps)))
        tasks.append(gen.task(f"t{i + 1}", rng.choice(usable), deps))
    avoid = [b.pos for b in gen.boxes] + [it.pos for it in gen.items]
    arena = Arena(w, h, _sized_zones(zones, tasks, w, h), chargers)
    mission = Mission(
        id=f"random-{n_tasks}t-{n_robots}r-s{seed}", arena=arena,
        robot_types={t: TYPES[t] for t in counts},
        robots=tuple(counted_robots(counts, arena, None, avoid)), tasks=tuple(tasks),
        boxes=tuple(gen.boxes), items=tuple(gen.items),
        name=f"random mission ({n_tasks} tasks, {n_robots} robots, seed {seed})",
        description="Generated by missions.generate.random_mission.")
    return check_mission(mission)


# m² a zone needs per box and per item delivered into it, and for the robots bringing them.
BOX_AREA, ITEM_AREA, ZONE_SPARE = 1.0, 0.25, 1.0


def _sized_zones(zones: tuple[Zone, ...], tasks: list[Task], w: float,
                 h: float) -> tuple[Zone, ...]:
    """The zones grown to hold what the tasks bring them (each box with room around it, each
    item, and space for the robots to come and go), keeping their centre (the edge zones stay
    against their wall). A 1.5 x 2 m zone that 4 boxes and 11 items had to fit into was full
    long before the last box got in."""
    out = []
    for z in zones:
        boxes = sum(1 for t in tasks if t.target == z.id and t.type == "push")
        items = sum(1 for t in tasks if t.target == z.id and t.type == "carry")
        r = z.rect
        zw, zh = r.xmax - r.xmin, r.ymax - r.ymin
        need = BOX_AREA * boxes + ITEM_AREA * items + ZONE_SPARE
        k = min(max(1.0, (need / (zw * zh)) ** 0.5), 0.45 * h / zh, 0.45 * w / zw)
        nw, nh = zw * k, zh * k
        cx, cy = (r.xmin + r.xmax) / 2, (r.ymin + r.ymax) / 2
        x0 = 0.0 if r.xmin <= 0.0 else (w - nw if r.xmax >= w else cx - nw / 2)
        out.append(Zone(z.id, Rect(round(x0, 3), round(cy - nh / 2, 3), round(x0 + nw, 3),
                                   round(cy + nh / 2, 3))))
    return tuple(out)


def warehouse_like(n_items: int, n_robots: int, seed: int) -> Mission:
    """DPTSS Fig. 1: `n_items` items at random places, each carried to the central zone
    by one gripper robot; no precedence between deliveries. Arena grows with the item count."""
    if n_items < 1 or n_robots < 1:
        raise ValueError("n_items and n_robots must be at least 1")
    rng = random.Random(seed)
    side = max(12.0, float(round(4.0 * n_items ** 0.5)))
    c = side / 2
    centre = Zone("centre", Rect(c - 1.0, c - 1.0, c + 1.0, c + 1.0))
    items: list[Item] = []
    while len(items) < n_items:
        p = (round(rng.uniform(0.5, side - 0.5), 2), round(rng.uniform(0.5, side - 0.5), 2))
        if max(abs(p[0] - c), abs(p[1] - c)) > 2.0:  # not already delivered
            items.append(Item(f"item{len(items) + 1}", p, mass=0.5))
    tasks = tuple(Task(f"deliver-{it.id}", "carry", (_role(("grip",), 1),), object=it.id,
                       target="centre") for it in items)
    gripper = RobotType("gripper", {"grip": 1.0, "push": 0.5}, speed=0.8, force=20.0,
                        battery=Battery(capacity=600.0, move=1.0, work=0.2))
    arena = Arena(side, side, (centre,), (Charger("dock", (0.5, 0.5), 40.0),))
    mission = Mission(
        id=f"warehouse-{n_items}i-{n_robots}r-s{seed}", arena=arena,
        robot_types={"gripper": gripper},
        robots=tuple(counted_robots({"gripper": n_robots}, arena, None, [i.pos for i in items])),
        tasks=tasks, items=tuple(items),
        name=f"warehouse ({n_items} items, {n_robots} robots, seed {seed})",
        description="Pick up every item and deliver it to the centre (DPTSS Fig. 1).")
    return check_mission(mission)


# The survey's three capability groups (SURVEY §3): "robots are assumed to be identical" (one
# body, one speed), only their rating of the subtasks' one capability differs.
SURVEY_GROUPS = ("high", "medium", "low")
SURVEY_CAP = "work"
SURVEY_DURATION = 2.0  # s of work at a subtask: short, the bench measures getting there
SURVEY_GAP = 0.6  # m kept between two start poses (two robot radii and a margin)


def survey_mission(n_robots: int = 50, n_subtasks: int = 5, seed: int = 0) -> Mission:
    """SURVEY §3's scenario: `n_robots` identical robots in three capability groups, task T
    divided into `n_subtasks` subtasks at random fixed places, each a dwell needing
    n_robots // n_subtasks robots (with 50 and 5, all robots converge: 10 on each).

    The groups' ratings are drawn from U(0.1, 1) as eq. (4) draws C_r,s, three values sorted so
    that high > medium > low (a rating belongs to a type here, not to a robot); robots join a
    group at random and start at random places. ValueError when a size is out of range."""
    if n_subtasks < 1 or n_robots < n_subtasks:
        raise ValueError("need at least 1 subtask and at least as many robots as subtasks")
    rng = random.Random(seed)
    w, h = arena_for(n_robots)
    ratings = sorted((round(rng.uniform(0.1, 1.0), 3) for _ in SURVEY_GROUPS), reverse=True)
    types = {g: RobotType(g, {SURVEY_CAP: c}) for g, c in zip(SURVEY_GROUPS, ratings)}
    places = _apart(rng, w, h, n_subtasks, 2.0, [])
    tasks = tuple(Task(f"t{i + 1}", "dwell", (_role((SURVEY_CAP,), n_robots // n_subtasks),),
                       location=p, duration=SURVEY_DURATION) for i, p in enumerate(places))
    starts = _apart(rng, w, h, n_robots, SURVEY_GAP, places)
    robots = tuple(Robot(f"r{i + 1}", rng.choice(SURVEY_GROUPS), (x, y, 0.0))
                   for i, (x, y) in enumerate(starts))
    mission = Mission(
        id=f"survey-{n_subtasks}s-{n_robots}r-s{seed}", arena=Arena(w, h),
        robot_types={g: types[g] for g in SURVEY_GROUPS if any(r.type == g for r in robots)},
        robots=robots, tasks=tasks,
        name=f"survey §3 ({n_subtasks} subtasks, {n_robots} robots, seed {seed})",
        description="Generated by missions.generate.survey_mission (SURVEY §3).")
    return check_mission(mission)


def _apart(rng: random.Random, w: float, h: float, n: int, gap: float,
           taken: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """`n` random points 1 m inside the walls, each `gap` from the others and from `taken`
    (rejection sampling: the arena grows with the fleet, so it stays sparse)."""
    out: list[tuple[float, float]] = []
    while len(out) < n:
        p = (round(rng.uniform(1.0, w - 1.0), 2), round(rng.uniform(1.0, h - 1.0), 2))
        if all(math.dist(p, q) >= gap for q in [*taken, *out]):
            out.append(p)
    return out


from .retirement import retirement_mission  # noqa: E402  (RETIRE Table 1; its own module)

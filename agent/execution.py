"""Execution controllers: how a coalition member turns its task into body commands.

Each task type is a short list of steps. `approach` drives to where the task begins; arriving
there makes the member `ready` (announced with a Join(ready=True)); when every member is ready the
coalition starts in sync and the member walks through its steps, each a body command or a wait
whose end is seen in body updates (arrival, item held, inside the zone), in world task events
(a rider boarded) or in time (an inspection point's dwell). Whether the task is achieved is
always the world's call, never the controller's (docs/world.md gives the command semantics).

Board tasks have two roles (missions/docs: carrier first, then rider): the carrier drives to the
rider, waits for the world to report the rider aboard, and drives to the target zone; the rider
boards the carrier and alights once carried inside the zone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from missions.model import Mission, Point, Task, distance
from protocol.messages import Command, TaskEvent

ARRIVE_TOLERANCE = 0.35  # metres: close enough to count as arrived
PUSH_STANDOFF = 0.15  # metres between the robot's rim and the box side it pushes
# Every member of a coalition approaches the same point, so all but the first find it taken
# and the world stops them nearby (world/controller.py STUCK_NEAR: a crowded spot). A body
# stopped within crowd_near(task) of its approach point has therefore arrived, for the task
# types whose work command places the body itself (push: behind a box face; dwell: anywhere
# within the world's presence radius 0.75 + 0.5 sqrt(reqno), the same formula), so being a
# little off costs nothing; a grip still needs the exact spot.
SELF_PLACING = ("push", "dwell")
# The same crowding at a carry's drop-off: the zone centre may be taken (by the box another
# coalition pushed there, or a robot), and the world stops the carrier within STUCK_NEAR of it;
# inside the zone that is as good as the centre, since the item only has to lie in the zone.
STUCK_NEAR = 1.0
ZONE_MARGIN = 0.1
HOLD_MARGIN = 0.25  # seconds beyond an inspection point's dwell before moving on ...
HOLD_FACTOR = 3.0  # ... at the latest, when the world did not report the point seen
GRIP_WAIT = 1.0  # seconds for a grip to show in the body state before fetching again
# The world grips an item within robot radius + item radius + 0.15 m (world/handling.py): a
# body stopped that close (the last centimetres blocked by a wall or a crowd) need not get
# closer, it grips from there. (At 0.1 a carrier the world had stopped 0.48 m from its item,
# within the world's 0.5 m, waited there for ever: 30 robots, t39.)
GRIP_MARGIN = 0.149
# sim s a body may stand still short of its approach goal before it is sent there again (the
# world stops a robot near a goal something occupies: once the crowd has gone it gets there)
REAPPROACH_AFTER = 5.0
# The members of a carry by several robots each take their own grip point round the item (slot
# k of n at angle 2 pi k / n, just beyond touching): all driving to the item's centre, the last
# ones stopped 0.5-0.8 m off behind the first and never gripped (3-robot carries at 30 robots
# gave up, again and again, "not ready").
GRIP_SLOT_GAP = 0.05
SLOT_STEP = 0.35  # metres between the candidate drop-off points of a zone
BOX_CLEARANCE = 0.75  # metres from a box's drop-off point to any other object, when possible
ITEM_CLEARANCE = 0.3
# metres a pushed box's drop-off point keeps from its zone's edge (past its half size): pushed
# to 6 cm from the edge, box-t7 stopped 7 cm short, 1 cm outside its zone, for good
BOX_EDGE = 0.15
PATH_MARGIN = 0.1  # metres a pushed box's way to its drop-off point keeps from other objects
ZONE_CROWD = 1.0  # metres round a zone whose objects a box's way into it must pass
# A pushed box that moved less than RETARGET_MOVED in RETARGET_AFTER sim s is sent to the zone's
# free point chosen anew when that is RETARGET_SHIFT or more from its goal: the point chosen at
# the push's start, 120 s earlier, was taken when the box came (box-t31, 30 robots: it stood
# 0.1 m short of its zone, the way to that point barred by a box, for 140 s until its pusher
# gave up; sent to the free point then, it was in within 13 s).
RETARGET_AFTER = 10.0
RETARGET_MOVED = 0.1
RETARGET_SHIFT = 0.3
REDROP_NEARER = 0.1  # m: a carrier this much nearer its drop-off point is getting there
CARRIER, RIDER = 0, 1  # role indices of a board task


def crowd_near(task: Task) -> float:
    return 0.75 + 0.5 * math.sqrt(max(1, task.reqno))


@dataclass
class Body:
    x: float = 0.0
    y: float = 0.0
    battery: float = 0.0
    moving: bool = False
    carrying: str = ""
    stopped: bool = False
    task: str | None = None  # the task the world has the body on (None: not reported)

    @property
    def pos(self) -> Point:
        return (self.x, self.y)


@dataclass
class Controller:
    mission: Mission
    robot: str
    task: Task
    role: int = 0
    partner: str = ""  # board: the other member (rider for the carrier, carrier for the rider)
    meet: Point | None = None  # board: where the carrier picks the rider up
    phase: str = "approach"  # approach -> ready -> work -> finished
    step: int = 0  # index of the current work step
    goal: Point | None = None  # where the current step drives to
    hold_until: float = -1.0  # a timed wait in progress (inspection dwell)
    boarded: bool = False  # board: the world reported the rider aboard
    points_left: int = 1_000_000  # inspect: points the world still counts as unseen
    slot: int = 0  # this member's place among the coalition's members (robot order) ...
    slots: int = 1  # ... and how many there are: a carry's grip points round its item
    objects: dict[str, Point] = field(default_factory=dict)  # live object positions
    issued: list[Command] = field(default_factory=list)
    _drop_at: Point | None = None  # the carry's drop-off point, chosen when it is first needed
    _still_since: float = -1.0  # approaching: since when the body stands still short of it
    _nearest: tuple[float, float] | None = None  # carrying: nearest to the drop-off, and when
    _push_goal: Point | None = None  # push: where the box was last sent ...
    _push_mark: Point | None = None  # ... where it lay at the last look (RETARGET_AFTER) ...
    _look_at: float = -1.0  # ... and when to look next (-1: not pushing)

    # ---------------------------------------------------------------- public
    def begin(self, body: Body) -> list[Command]:
        """Start approaching; returns the commands to send now."""
        p = self.approach_point(body)
        if self.mission.zero_travel or distance(body.pos, p) <= ARRIVE_TOLERANCE:
            self.phase = "ready"
            return []
        self.goal = p
        return [self._cmd("goto", x=p[0], y=p[1])]

    def on_body(self, body: Body, now: float) -> list[Command]:
        """React to a body update: arrivals complete the approach and work steps; a body that
        stopped short of its approach goal is sent there again now and then."""
        if self.phase == "approach":
            if self._arrived(body):
                self.phase = "ready"
            elif body.moving or self.goal is None:
                self._still_since = -1.0
            elif self._still_since < 0.0:
                self._still_since = now
            elif now - self._still_since >= REAPPROACH_AFTER:
                self._still_since = now
                return [self._cmd("goto", x=self.goal[0], y=self.goal[1])]
            return []
        if self.phase == "work":
            out = self._advance(body, now)
            return out + self._redrop(body, now) + self._retarget(now)
        return []

    def on_world(self, ev: TaskEvent, body: Body, now: float) -> list[Command]:
        """A task event for this task (the world saw the rider board, for instance)."""
        if self.task.type == "board" and ev.state in ("started", "progress") and (
                self.partner in ev.robots or self.robot in ev.robots):
            self.boarded = True
        if self.task.type == "inspect" and ev.state in ("started", "progress"):
            self.points_left = min(self.points_left, round(ev.remaining))
        return self._advance(body, now) if self.phase == "work" else []

    def on_tick(self, body: Body, now: float) -> list[Command]:
        return self._advance(body, now) if self.phase == "work" else []

    def _redrop(self, body: Body, now: float) -> list[Command]:
        """A carrier that got no nearer its drop-off point for REAPPROACH_AFTER drives to the
        zone's free point nearest to it: the zone's objects bar the way to the point chosen
        when it set out (t39, 30 robots: 9 cm outside a crowded zone, 2.2 m from its point, for
        58 s until it gave up); or, when that is where it goes, tries again."""
        # (called after _advance: a carrier that arrived is on its release step by now)
        if not (self.task.type == "carry" and self.task.target and self._step_kind() == "goto") \
                or self.goal is None:
            return []
        # (getting no nearer, not only standing still: a carrier jostled by idle robots at a
        # zone's edge wandered 4 m along a wall for 90 s, t2 at 30 robots)
        d = distance(body.pos, self.goal)
        if self._nearest is None or d < self._nearest[0] - REDROP_NEARER:
            self._nearest = (d, now)
            return []
        if now - self._nearest[1] < REAPPROACH_AFTER:
            return []
        self._nearest = (d, now)
        new = self.drop_point(near=body.pos)
        if self._drop_at is None or distance(new, self._drop_at) >= RETARGET_SHIFT:
            self._drop_at = new
            self._nearest = (distance(body.pos, new), now)
        self.goal = self._drop_at
        return [self._cmd("goto", x=self._drop_at[0], y=self._drop_at[1])]

    def _retarget(self, now: float) -> list[Command]:
        """A push whose box has not moved since the last look goes to the zone's free point
        as it is now, if that moved (RETARGET_AFTER). Looked at as body updates come (every
        0.5 sim s at least from a real world), not on a timer of its own: a decision more,
        even one that changes nothing, can change the next plan."""
        if not (self._step_kind() == "push" and 0.0 <= self._look_at <= now):
            return []
        self._look_at = now + RETARGET_AFTER
        box, mark = self._object_pos(), self._push_mark
        self._push_mark = box
        if box is None or mark is None or distance(box, mark) >= RETARGET_MOVED:
            return []
        end = self.drop_point()
        if self._push_goal is not None and distance(end, self._push_goal) < RETARGET_SHIFT:
            return []
        self._push_goal = end
        return [self._cmd("push", target=self.task.object, x=end[0], y=end[1])]

    def start(self, body: Body, now: float) -> list[Command]:
        """The synchronised start: every member is ready."""
        self.phase = "work"
        self.step = 0
        self._drop_at = None
        self._nearest = None
        return self._step_commands(body, now) + self._advance(body, now)

    def stop(self, body: Body | None = None) -> list[Command]:
        """Stop working on the task; a carrier leaving it lets go of the item first, or the
        item would ride with it for ever out of everyone else's reach."""
        out = []
        if body is not None and self.task.type == "carry" and (
                body.carrying == self.task.object or self._grip_outstanding()):
            out.append(self._cmd("release", target=self.task.object))
        return out + [self._cmd("stop")]

    def _grip_outstanding(self) -> bool:
        """A grip went out that no release followed: the world may have applied it before
        the body's report of it came back (a robot giving up in the instant it gripped drove
        off with the item, and the carry was held by it for ever)."""
        last = next((c.kind for c in reversed(self.issued) if c.kind in ("grip", "release")),
                    None)
        return last == "grip"

    def resume(self, body: Body, now: float) -> list[Command]:
        """The commands of the current phase again. After a cut the world may have taken the
        robot for dead (stopped it, made it let go of what it carried): a carry whose item is
        no longer held goes back to fetching it."""
        if self.phase == "approach":
            p = self.approach_point(body)
            self.goal = p
            return [] if self.mission.zero_travel else [self._cmd("goto", x=p[0], y=p[1])]
        if self.phase != "work":
            return []
        if self.task.type == "carry" and self.step >= 2 and body.carrying != self.task.object:
            self.step = 0
        return self._step_commands(body, now) + self._advance(body, now)

    @property
    def ready(self) -> bool:
        return self.phase in ("ready", "work", "finished")

    @property
    def wake_at(self) -> float | None:
        """When a timed wait ends (the core asks for a wake-up then)."""
        return self.hold_until if self.hold_until >= 0 else None

    # ---------------------------------------------------------------- internals
    @property
    def _drop(self) -> Point:
        if self._drop_at is None:
            t = self.task
            self._drop_at = self.drop_point() if t.target else self.mission.task_end(t)
        return self._drop_at

    def approach_point(self, body: Body) -> Point:
        m, t = self.mission, self.task
        if t.type == "board":
            if self.role == CARRIER and self.meet is not None:
                return self.meet
            return body.pos  # the rider waits where it is
        start = self._object_pos() or m.task_start(t)
        if t.type == "carry":
            return self._grip_point(start)
        if t.type == "push" and t.object and not m.zero_travel:
            box = m.box(t.object)
            goal = m.task_end(t)
            dx, dy = start[0] - goal[0], start[1] - goal[1]
            n = math.hypot(dx, dy) or 1.0
            rt = m.robot_type(self.robot)
            off = max(box.size) / 2.0 + rt.radius + PUSH_STANDOFF
            return (start[0] + dx / n * off, start[1] + dy / n * off)
        return start

    def _grip_point(self, item: Point) -> Point:
        """Where this member grips the item lying at `item`: the item itself for one carrier;
        its own point round it for several, slot 0 on the side of the drop-off."""
        m, t = self.mission, self.task
        if self.slots <= 1 or m.zero_travel or not t.object:
            return item
        goal = self._drop
        base = math.atan2(goal[1] - item[1], goal[0] - item[0])
        ang = base + 2.0 * math.pi * (self.slot % self.slots) / self.slots
        r = m.robot_type(self.robot).radius + m.item(t.object).radius + GRIP_SLOT_GAP
        return (item[0] + r * math.cos(ang), item[1] + r * math.sin(ang))

    def _grip_reach(self) -> float:
        m = self.mission
        return m.robot_type(self.robot).radius + m.item(self.task.object).radius + GRIP_MARGIN

    def drop_point(self, near: Point | None = None) -> Point:
        """Where in its target zone this task's box or item goes: the zone's centre unless
        other objects lie there already, then the free point (on a SLOT_STEP grid) nearest
        the centre (or to `near`) with room around it, or else the roomiest one. A zone that
        many tasks fill has every box pushed onto the one centre otherwise, and the last ones
        never get in."""
        m, t = self.mission, self.task
        rect = m.arena.zone(t.target).rect
        centre = rect.center
        if m.zero_travel:
            return centre
        if t.type == "push":
            half, need = max(m.box(t.object).size) / 2.0 + BOX_EDGE, BOX_CLEARANCE
        else:
            half, need = m.robot_type(self.robot).radius, ITEM_CLEARANCE
        others = [p for oid, p in self.objects.items() if oid != t.object
                  and rect.contains(p[0], p[1], -need)]
        if not others:
            return centre
        xs = _grid(rect.xmin + half, rect.xmax - half) or [centre[0]]
        ys = _grid(rect.ymin + half, rect.ymax - half) or [centre[1]]

        def room(p: Point) -> float:
            return min(distance(p, q) for q in others)

        cands = [(x, y) for x in xs for y in ys]
        box = self._object_pos() if t.type == "push" else None
        # The nearest roomy point, and for a push the nearest roomy one the box can get to
        # (pushed through the boxes already at the zone's edge, box-t79 (50 robots) stuck there
        # for 330 s, a coalition after another): the points in order of preference, checked
        # until the answer is known rather than every point of a filled zone checked.
        first_roomy = None
        crowd = None
        for p in sorted(cands, key=lambda p: (distance(p, near or centre), distance(p, centre),
                                              p)):
            if room(p) < need:
                continue
            if box is None:
                return p
            if first_roomy is None:
                first_roomy, crowd = p, self._crowd()
            if _box_can_reach(box, p, crowd):
                return p
        if first_roomy is not None:  # none reachable: the nearest roomy point all the same
            return first_roomy
        return max(cands, key=lambda p: (room(p), -distance(p, centre)))

    def _crowd(self) -> list[tuple[Point, float]]:
        """What lies in and round this push's zone, each with how far its centre must stay
        from the box's (objects elsewhere are still to be moved, and the world goes round
        them). Half widths, a box's larger side: passing square boxes side by side need that
        much, and their half diagonals ruled out every point of a filled zone."""
        m = self.mission
        rect = m.arena.zone(self.task.target).rect
        own = max(m.box(self.task.object).size) / 2.0 + PATH_MARGIN
        sizes = {b.id: max(b.size) / 2.0 for b in m.boxes}
        sizes.update({i.id: i.radius for i in m.items})
        return [(q, own + sizes[oid]) for oid, q in self.objects.items()
                if oid != self.task.object and oid in sizes
                and rect.contains(q[0], q[1], -ZONE_CROWD)]

    def _object_pos(self) -> Point | None:
        """Where the task's box or item is now (it may have been moved or dropped)."""
        t = self.task
        if t.type in ("push", "carry") and t.object:
            return self.objects.get(t.object)
        return None

    def _arrived(self, body: Body) -> bool:
        if self.goal is None:
            return True
        if body.moving:
            return False
        d = distance(body.pos, self.goal)
        if d <= ARRIVE_TOLERANCE:
            return True
        t = self.task
        item = self._object_pos()
        if t.type == "carry" and item is not None and self._to_item() and \
                distance(body.pos, item) <= self._grip_reach():
            return True
        if self.phase == "approach":
            return t.type in SELF_PLACING and d <= crowd_near(t)
        return (t.type == "carry" and self.phase == "work" and d <= STUCK_NEAR and bool(t.target)
                and self.mission.arena.zone(t.target).rect.contains(body.x, body.y,
                                                                    ZONE_MARGIN))

    def _to_item(self) -> bool:
        """Driving to the carry's item (approaching, or fetching it again)."""
        if self.phase == "approach":
            return True
        return self.phase == "work" and self._step_kind() == "fetch"

    def _step_kind(self) -> str | None:
        """The kind of the current work step (None past the last)."""
        steps = self._steps()
        return steps[self.step][0] if self.step < len(steps) else None

    def _steps(self) -> list[tuple[str, Point | None]]:
        """(step kind, point it drives to or None) for the task's type and this role."""
        m, t = self.mission, self.task
        if t.type == "carry":
            return [("fetch", None), ("grip", None), ("goto", self._drop), ("release", None)]
        if t.type == "inspect":
            return [("inspect", p) for p in t.points]
        if t.type == "push":
            return [("push", None)]
        if t.type == "recharge":
            return [("dock", None)]
        if t.type == "board":
            if self.role == CARRIER:
                return [("await_boarded", None), ("goto", m.task_end(t))]
            return [("board", None), ("await_in_zone", None), ("alight", None)]
        return [("dwell", None)]

    def _step_commands(self, body: Body, now: float) -> list[Command]:
        steps = self._steps()
        if self.step >= len(steps):
            self.phase = "finished"
            return []
        kind, point = steps[self.step]
        m, t = self.mission, self.task
        self.goal = point
        self.hold_until = -1.0
        if kind == "goto" and point is not None:
            return [self._cmd("goto", x=point[0], y=point[1])]
        if kind == "fetch":
            p = self._grip_point(self._object_pos() or m.task_start(t))
            self.goal = p
            if m.zero_travel or distance(body.pos, p) <= ARRIVE_TOLERANCE:
                return []
            return [self._cmd("goto", x=p[0], y=p[1])]
        if kind == "inspect" and point is not None:
            return [self._cmd("inspect", x=point[0], y=point[1], duration=t.duration)]
        if kind == "grip":
            self.hold_until = now + GRIP_WAIT
            return [self._cmd("grip", target=t.object)]
        if kind == "release":
            return [self._cmd("release", target=t.object)]
        if kind == "push":
            end = self.drop_point() if t.target else m.task_end(t)
            self._push_goal, self._push_mark = end, self._object_pos()
            self._look_at = now + RETARGET_AFTER if t.target and not m.zero_travel else -1.0
            return [self._cmd("push", target=t.object, x=end[0], y=end[1])]
        if kind == "dock":
            c = m.task_start(t)
            return [self._cmd("dock", target=t.target, x=c[0], y=c[1])]
        if kind == "board":
            return [self._cmd("board", target=self.partner)]
        if kind == "alight":
            return [self._cmd("alight")]
        if kind in ("await_boarded", "await_in_zone"):
            return []  # nothing to command: _advance sees when the wait is over
        loc = m.task_start(t)
        return [self._cmd("dwell", x=loc[0], y=loc[1], duration=t.duration)]

    def _step_done(self, kind: str, body: Body, now: float) -> bool:
        if kind in ("goto", "fetch"):
            return self._arrived(body)
        if kind == "inspect":
            if self.hold_until < 0:
                if not self._arrived(body):
                    return False
                # The world counts the point after its dwell and reports the points left; if
                # no such report comes, move on after a generous multiple of the dwell.
                self.hold_until = now + HOLD_FACTOR * self.task.duration + HOLD_MARGIN
            left = len(self.task.points) - (self.step + 1)
            return self.points_left <= left or now >= self.hold_until
        if kind == "grip":
            if body.carrying == self.task.object:
                return True
            if now >= self.hold_until >= 0:  # refused (out of reach): fetch it again
                self.step -= 2  # _advance steps forward to "fetch"
                return True
            return False
        if kind == "release":
            return body.carrying == ""
        if kind == "board":
            return self.boarded
        if kind == "await_boarded":
            return self.boarded
        if kind == "await_in_zone":
            zone = self.mission.arena.zone(self.task.target).rect
            return self.mission.zero_travel or (zone.contains(body.x, body.y) and not body.moving)
        return False  # dwell, push, dock, alight: the world says when the task is achieved

    def _advance(self, body: Body, now: float) -> list[Command]:
        out: list[Command] = []
        steps = self._steps()
        while self.step < len(steps) and self._step_done(steps[self.step][0], body, now):
            self.step += 1
            out += self._step_commands(body, now)
        return out

    def _cmd(self, kind: str, *, x: float = 0.0, y: float = 0.0, target: str = "",
             duration: float = 0.0) -> Command:
        c = Command(robot=self.robot, kind=kind, task=self.task.id, x=x, y=y, target=target,
                    duration=duration)
        self.issued.append(c)
        return c


def _box_can_reach(box: Point, p: Point, crowd: list[tuple[Point, float]]) -> bool:
    """Can a box be pushed from `box` to `p` in a staircase (the world pushes along one axis,
    then the other, either first) keeping clear of the crowd (`Controller._crowd`)?"""
    for corner in ((p[0], box[1]), (box[0], p[1])):
        if all(_segment_gap(q, box, corner) >= r and _segment_gap(q, corner, p) >= r
               for q, r in crowd):
            return True
    return False


def _segment_gap(q: Point, a: Point, b: Point) -> float:
    """Distance from point q to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = dx * dx + dy * dy
    k = 0.0 if n <= 1e-12 else max(0.0, min(1.0, ((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / n))
    return math.hypot(q[0] - a[0] - k * dx, q[1] - a[1] - k * dy)


def _grid(lo: float, hi: float) -> list[float]:
    """Points from lo to hi at SLOT_STEP, centred in the span."""
    if hi < lo:
        return []
    n = int((hi - lo) / SLOT_STEP) + 1
    start = (lo + hi - (n - 1) * SLOT_STEP) / 2.0
    return [round(start + k * SLOT_STEP, 6) for k in range(n)]

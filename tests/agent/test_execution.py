"""Execution controllers: resuming the current phase after a cut."""

from __future__ import annotations

import math
from pathlib import Path

from agent.events import Resync
from agent.execution import Body, Controller
from missions.loader import load_mission
from protocol.messages import Command

from agent_kit import bodies, dwell_mission, started_core, task

ROOT = Path(__file__).resolve().parents[2]


def test_a_dwell_at_work_is_commanded_again():
    m = dwell_mission(task("t1", "x", 1, 5))
    ctl = Controller(m, "r1", m.task_by_id["t1"])
    assert ctl.begin(Body()) == [] and ctl.ready
    first = ctl.start(Body(), 1.0)
    again = ctl.resume(Body(), 2.0)
    assert [c.kind for c in first] == [c.kind for c in again] == ["dwell"]


def test_a_carry_whose_item_was_dropped_goes_back_to_fetch_it():
    m = load_mission(ROOT / "missions/push-carry-inspect.toml")
    t = m.task_by_id["carry-cylinder"]
    robot = next(r for r in m.robots if m.robot_type(r.id).has_all(("grip",))).id
    ctl = Controller(m, robot, t, objects={"cylinder": (6.0, 7.0)})
    ctl.phase, ctl.step = "work", 2  # driving to the goal with the item
    (cmd,) = ctl.resume(Body(x=1.0, y=1.0, carrying=""), 10.0)  # the world made it let go
    assert ctl.step == 0 and cmd.kind == "goto" and (cmd.x, cmd.y) == (6.0, 7.0)
    ctl.phase, ctl.step = "work", 2
    (cmd,) = ctl.resume(Body(x=1.0, y=1.0, carrying="cylinder"), 10.0)  # still holds it
    assert ctl.step == 2 and cmd.kind == "goto" and (cmd.x, cmd.y) == m.task_end(t)


def test_a_resync_commands_the_body_again_for_the_task_in_hand():
    m = dwell_mission(task("t1", "x", 1, 5), fleet="a = 1")
    core, actions = started_core(m, "r1")
    assert [c.kind for c in bodies(actions, Command)] == ["dwell"]
    again = core.handle(Resync(3.0))
    assert [c.kind for c in bodies(again, Command)] == ["dwell"]


def carry_controller(objects: dict | None = None) -> tuple[Controller, object]:
    m = load_mission(ROOT / "missions/push-carry-inspect.toml")
    t = m.task_by_id["carry-cylinder"]
    robot = next(r for r in m.robots if m.robot_type(r.id).has_all(("grip",))).id
    return Controller(m, robot, t, objects=dict(objects or {"cylinder": (6.0, 7.0)})), m


def test_a_carrier_that_leaves_its_task_lets_go_of_the_item():
    ctl, _ = carry_controller()
    assert [c.kind for c in ctl.stop(Body(carrying="cylinder"))] == ["release", "stop"]
    assert [c.kind for c in ctl.stop(Body(carrying=""))] == ["stop"]
    assert [c.kind for c in ctl.stop()] == ["stop"]


def test_a_carrier_leaving_in_the_instant_it_gripped_lets_go_too():
    """Its grip went out, the body's report of holding the item had not come back: a robot
    that gave the task up then drove off with the item (stopped, not released)."""
    ctl, _ = carry_controller()
    ctl.issued.append(ctl._cmd("grip", target="cylinder"))
    assert [c.kind for c in ctl.stop(Body(carrying=""))] == ["release", "stop"]
    ctl, _ = carry_controller()
    ctl.issued += [ctl._cmd("grip", target="cylinder"), ctl._cmd("release", target="cylinder")]
    assert [c.kind for c in ctl.stop(Body(carrying=""))] == ["stop"]


def test_a_carrier_stopped_within_grip_reach_of_the_item_has_arrived():
    ctl, m = carry_controller()
    ctl.begin(Body(x=1.0, y=1.0))
    assert ctl.phase == "approach"
    reach = m.robot_type(ctl.robot).radius + m.item("cylinder").radius + 0.05
    assert reach > 0.35  # farther than the arrival tolerance ...
    near = Body(x=6.0 + reach, y=7.0)  # ... blocked short of it, but within grip reach
    assert ctl.on_body(Body(x=6.0 + reach + 0.2, y=7.0), 1.0) == [] and ctl.phase == "approach"
    ctl.on_body(near, 2.0)
    assert ctl.phase == "ready"


def test_drop_off_goes_to_the_centre_of_an_empty_zone_and_to_a_free_spot_of_a_full_one():
    ctl, m = carry_controller()
    rect = m.arena.zone(ctl.task.target).rect
    assert ctl.drop_point() == rect.center
    ctl.objects["box-x"] = rect.center  # something lies on the centre now
    p = ctl.drop_point()
    assert rect.contains(*p) and p != rect.center
    from missions.model import distance
    assert distance(p, rect.center) >= 0.3 - 1e-9


def test_three_carriers_each_take_their_own_grip_point_and_all_get_ready():
    """Closed loop with the world: all driving to the item's centre, the third member of a
    3-robot carry was stopped 0.5-0.8 m off behind the other two and never got ready (so the
    synchronised start never came)."""
    from missions.model import Item, Rect, Task, Zone
    from tests.world.builders import GRIPPER, mission, role
    from world import WorldSim

    robots = [("g1", GRIPPER, (2.0, 3.0)), ("g2", GRIPPER, (2.0, 6.0)), ("g3", GRIPPER, (2.0, 9.0))]
    m = mission(robots, items=[Item("it", (9.0, 6.0))],
                zones=[Zone("east", Rect(16.0, 5.0, 18.0, 7.0))],
                tasks=[Task("c", "carry", (role("gripper", count=3),), object="it",
                            target="east")])
    sim = WorldSim(m, seed=0)
    ctls = {rid: Controller(m, rid, m.tasks[0], objects={"it": (9.0, 6.0)}, slot=k, slots=3)
            for k, (rid, _, _) in enumerate(robots)}
    points = [ctl.approach_point(Body()) for ctl in ctls.values()]
    assert len({(round(x, 3), round(y, 3)) for x, y in points}) == 3

    def body(rid: str) -> Body:
        rb = next(r for r in sim.state().robots if r.id == rid)
        return Body(x=rb.x, y=rb.y, moving=rb.speed > 0.02, carrying=rb.carrying)

    for rid, ctl in ctls.items():
        sim.apply_all(ctl.begin(body(rid)))
    t = 0.0
    while t < 40.0 and not all(c.ready for c in ctls.values()):
        sim.advance(0.2)
        t += 0.2
        for rid, ctl in ctls.items():
            sim.apply_all(ctl.on_body(body(rid), t))
    assert all(c.ready for c in ctls.values()), {r: body(r) for r in ctls}
    reach = GRIPPER.radius + 0.1 + 0.15  # world/handling.py: radius + item radius + reach
    assert all(math.dist(body(r).pos, (9.0, 6.0)) <= reach for r in ctls)


def test_a_pushed_box_s_drop_off_keeps_off_its_zone_s_edge():
    """Pushed to 6 cm from its zone's edge, box-t7 stopped short, 1 cm outside, for good."""
    from missions.model import Box, Rect, Task, Zone
    from tests.world.builders import PUSHER, mission, role

    zone = Rect(10.0, 4.0, 11.3, 5.3)  # wholly on the drop-off grid of a 0.6 m box
    m = mission([("r1", PUSHER, (3.0, 3.0))], boxes=[Box("b", (5.0, 5.0), (0.6, 0.6), 5.0, 0.5)],
                zones=[Zone("z", zone)],
                tasks=[Task("p", "push", (role("push"),), object="b", target="z")])
    ctl = Controller(m, "r1", m.tasks[0], objects={"other": zone.center})
    x, y = ctl.drop_point()
    keep = 0.3 + 0.1  # half the box, and room to spare
    assert zone.xmin + keep <= x <= zone.xmax - keep and zone.ymin + keep <= y <= zone.ymax - keep


def test_a_carrier_the_world_stopped_within_its_grip_reach_has_arrived():
    """The world grips within radius + item radius + 0.15 m; a carrier it stopped 0.48 m from
    its item (0.13 beyond touching) waited there for ever, counting itself not arrived."""
    ctl, m = carry_controller()
    ctl.begin(Body(x=1.0, y=1.0))
    touching = m.robot_type(ctl.robot).radius + m.item("cylinder").radius
    ctl.on_body(Body(x=6.0 + touching + 0.13, y=7.0), 1.0)
    assert ctl.phase == "ready"


def test_a_body_standing_still_short_of_its_approach_goal_is_sent_there_again():
    ctl, _ = carry_controller()
    first = ctl.begin(Body(x=1.0, y=1.0))
    short = Body(x=3.0, y=4.0)  # stopped (by a crowd) 4 m short of the item
    assert ctl.on_body(short, 10.0) == [] and ctl.on_body(short, 14.0) == []
    again = ctl.on_body(short, 15.0)
    assert [(c.kind, c.x, c.y) for c in again] == [(c.kind, c.x, c.y) for c in first]
    assert ctl.on_body(Body(x=3.5, y=4.5, moving=True), 16.0) == []  # on its way again
    assert ctl.on_body(short, 17.0) == [] and ctl.on_body(short, 21.9) == []


def _pushed_box_mission(start: tuple[float, float], others: dict[str, tuple[float, float]]):
    """One pusher, box "b" at `start` to push into zone "z" (10..14 x 4..7), other boxes at
    `others` (lying in or by the zone)."""
    from missions.model import Box, Rect, Task, Zone
    from tests.world.builders import PUSHER, mission, role

    boxes = [Box("b", start, (0.6, 0.6), 5.0, 0.5)] + \
        [Box(oid, p, (0.6, 0.6), 5.0, 0.5) for oid, p in others.items()]
    return mission([("r1", PUSHER, (3.0, 3.0))], boxes=boxes,
                   zones=[Zone("z", Rect(10.0, 4.0, 14.0, 7.0))], size=(20.0, 14.0),
                   tasks=[Task("p", "push", (role("push"),), object="b", target="z")])


def test_a_pushed_box_goes_to_a_free_spot_it_can_get_to_not_behind_the_boxes_at_the_edge():
    """box-t79 (50 robots) was sent to the free point nearest its zone's centre, behind the
    boxes already lying along the zone's edge, and stuck against them for 330 s."""
    from missions.model import Rect

    zone = Rect(10.0, 4.0, 14.0, 7.0)
    row = {f"w{i}": (10.4 + 0.7 * i, 6.4) for i in range(4)}  # along the north edge, to 12.8
    m = _pushed_box_mission((12.0, 12.0), row)
    ctl = Controller(m, "r1", m.tasks[0], objects={"b": (12.0, 12.0), **row})
    x, y = ctl.drop_point()
    assert zone.contains(x, y) and x > 13.1, (x, y)  # the open lane east of the row
    far = Controller(m, "r1", m.tasks[0], objects={"b": (12.0, 12.0)})
    assert far.drop_point() == zone.center  # (with nothing in the way: the centre)
    # With every free point behind the row, the centre-most one, as before.
    walled = {**row, "w4": (13.2, 6.4), "w5": (13.7, 5.7), "w6": (13.7, 5.0)}
    stuck = Controller(m, "r1", m.tasks[0], objects={"b": (12.0, 12.0), **walled})
    assert zone.contains(*stuck.drop_point())


def test_a_pushed_box_that_stopped_short_goes_to_the_zone_s_free_point_as_it_is_now():
    """box-t31 (30 robots): its drop-off point, chosen when the push began, was taken by the
    time the box came; the box stood 0.1 m short of its zone, the way barred, for 140 s."""
    from agent.execution import RETARGET_AFTER
    from missions.model import Box, Rect, Task, Zone
    from tests.world.builders import PUSHER, mission, role

    zone = Rect(10.0, 4.0, 14.0, 7.0)
    m = mission([("r1", PUSHER, (3.0, 3.0))], boxes=[Box("b", (8.0, 5.5), (0.6, 0.6), 5.0, 0.5)],
                zones=[Zone("z", zone)], size=(20.0, 14.0),
                tasks=[Task("p", "push", (role("push"),), object="b", target="z")])
    objects = {"b": (8.0, 5.5)}
    ctl = Controller(m, "r1", m.tasks[0], objects=objects)
    ctl.phase = "ready"
    first = ctl.start(Body(x=7.4, y=5.5), 20.0)
    assert [(c.kind, c.x, c.y) for c in first] == [("push", *zone.center)]
    assert ctl.wake_at is None  # (looked at as body updates come: no wake-up of its own)
    objects["b"] = (9.0, 5.5)  # on its way: nothing new
    assert ctl.on_body(Body(x=8.4, y=5.5), 20.0 + RETARGET_AFTER) == []
    objects["other"] = zone.center  # another box came to lie on its goal meanwhile
    assert ctl.on_body(Body(x=8.4, y=5.5), 35.0) == []  # (not yet time to look)
    again = ctl.on_body(Body(x=8.4, y=5.5), 40.0)  # stood still since 30
    assert [c.kind for c in again] == ["push"] and math.dist((again[0].x, again[0].y),
                                                            zone.center) >= 0.75
    assert ctl.on_body(Body(x=8.4, y=5.5), 50.0) == []  # the same free point: not sent again


def test_a_carrier_stuck_short_of_a_crowded_zone_drives_to_the_free_point_nearest_it():
    """t39 (30 robots): the carrier stood 9 cm outside a zone full of boxes and items, 2.2 m
    from the drop-off point chosen when it set out, until it gave up 58 s later."""
    from agent.execution import REAPPROACH_AFTER
    from missions.model import Item, Rect, Task, Zone
    from tests.world.builders import GRIPPER, mission, role

    zone = Rect(0.0, 8.0, 2.4, 12.0)
    lying = {f"o{i}": (0.6 + 0.5 * (i % 3), 9.2 + 0.5 * (i // 3)) for i in range(9)}
    m = mission([("g1", GRIPPER, (5.0, 10.0))], items=[Item("it", (5.0, 10.0))],
                zones=[Zone("z", zone)], size=(20.0, 14.0),
                tasks=[Task("c", "carry", (role("gripper"),), object="it", target="z")])
    ctl = Controller(m, "g1", m.tasks[0], objects={"it": (5.0, 10.0), **lying})
    ctl.phase, ctl.step = "work", 2  # driving to the drop-off with the item
    (go,) = ctl.resume(Body(x=5.0, y=10.0, carrying="it"), 40.0)
    first = (go.x, go.y)
    stuck = Body(x=2.5, y=10.3, carrying="it")
    assert math.dist(stuck.pos, first) > 1.0
    assert ctl.on_body(stuck, 50.0) == [] and ctl.on_body(stuck, 50.0 + REAPPROACH_AFTER / 2) == []
    (cmd,) = ctl.on_body(stuck, 50.0 + REAPPROACH_AFTER)
    assert cmd.kind == "goto" and zone.contains(cmd.x, cmd.y)
    assert math.dist(stuck.pos, (cmd.x, cmd.y)) < math.dist(stuck.pos, first)
    assert ctl.goal == (cmd.x, cmd.y) and ctl.step == 2
    assert ctl.on_body(Body(x=2.3, y=10.3, moving=True, carrying="it"), 56.0) == []
    # Jostled about without getting nearer counts as stuck too.
    out = []
    for k in range(1, 6):
        out += ctl.on_body(Body(x=2.3 + 0.3 * (k % 2), y=9.0 - 0.2 * k, moving=True,
                                carrying="it"), 56.0 + k * REAPPROACH_AFTER / 4)
    assert [c.kind for c in out] == ["goto"] and zone.contains(out[0].x, out[0].y)


def _reference_drop_point(ctl, near=None):
    """`Controller.drop_point` as it was written before issue 17: every roomy point of the
    zone checked for a way in, then the nearest taken."""
    from agent import execution as ex

    m, t = ctl.mission, ctl.task
    rect = m.arena.zone(t.target).rect
    centre = rect.center
    half, need = max(m.box(t.object).size) / 2.0 + ex.BOX_EDGE, ex.BOX_CLEARANCE
    others = [p for oid, p in ctl.objects.items() if oid != t.object
              and rect.contains(p[0], p[1], -need)]
    if not others:
        return centre
    xs = ex._grid(rect.xmin + half, rect.xmax - half) or [centre[0]]
    ys = ex._grid(rect.ymin + half, rect.ymax - half) or [centre[1]]

    def room(p):
        return min(ex.distance(p, q) for q in others)

    cands = [(x, y) for x in xs for y in ys]
    roomy = [p for p in cands if room(p) >= need]
    box = ctl._object_pos()
    if box is not None and roomy:
        crowd = ctl._crowd()
        roomy = [p for p in roomy if ex._box_can_reach(box, p, crowd)] or roomy
    if roomy:
        return min(roomy, key=lambda p: (ex.distance(p, near or centre),
                                         ex.distance(p, centre), p))
    return max(cands, key=lambda p: (room(p), -ex.distance(p, centre)))


def test_drop_points_are_the_nearest_reachable_ones_found_without_checking_every_point(
        monkeypatch):
    import random

    from agent import execution as ex

    zone = _pushed_box_mission((0.0, 0.0), {}).arena.zone("z").rect
    rng = random.Random(4)
    for case in range(40):
        row = {f"w{i}": (rng.uniform(9.8, 14.2), rng.uniform(3.8, 7.2))
               for i in range(rng.randint(0, 12))}
        start = (rng.uniform(1.0, 19.0), rng.uniform(1.0, 13.0))
        m = _pushed_box_mission(start, row)
        ctl = Controller(m, "r1", m.tasks[0], objects={"b": start, **row})
        near = None if case % 2 else (rng.uniform(9.0, 15.0), rng.uniform(3.0, 8.0))
        checks = []
        real = ex._box_can_reach
        monkeypatch.setattr(ex, "_box_can_reach", lambda *a: checks.append(1) or real(*a))
        got = ctl.drop_point(near)
        monkeypatch.setattr(ex, "_box_can_reach", real)
        assert got == _reference_drop_point(ctl, near), case
    # the row along the north edge: the answer is the first roomy point with a way in, and
    # only the roomy points nearer the centre than it were checked
    row = {f"w{i}": (10.4 + 0.7 * i, 6.4) for i in range(4)}
    m = _pushed_box_mission((12.0, 12.0), row)
    ctl = Controller(m, "r1", m.tasks[0], objects={"b": (12.0, 12.0), **row})
    checks = []
    real = ex._box_can_reach
    monkeypatch.setattr(ex, "_box_can_reach", lambda *a: checks.append(1) or real(*a))
    ctl.drop_point()
    monkeypatch.setattr(ex, "_box_can_reach", real)
    roomy = sum(1 for x in ex._grid(10.0 + 0.3 + ex.BOX_EDGE, 14.0 - 0.3 - ex.BOX_EDGE)
                for y in ex._grid(4.0 + 0.3 + ex.BOX_EDGE, 7.0 - 0.3 - ex.BOX_EDGE)
                if min(math.dist((x, y), q) for q in row.values()) >= ex.BOX_CLEARANCE)
    assert 0 < len(checks) < roomy

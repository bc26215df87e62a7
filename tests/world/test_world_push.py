"""Push physics: a heavy box needs k pushers because of friction, not because of a flag."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from missions.model import Box, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import PUSHER, mission, role
from world import WorldSim
from world.space import G

FORCE = PUSHER.force


def push_sim(n_pushers: int, box_mass: float, friction: float = 0.5, seed: int = 0) -> WorldSim:
    box = Box("b1", (8.0, 6.0), size=(0.6, 0.6), mass=box_mass, friction=friction)
    robots = [(f"r{i}", PUSHER, (3.0, 4.5 + 1.0 * i)) for i in range(n_pushers)]
    m = mission(robots, boxes=[box], zones=[Zone("goal", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("p1", "push", (role("push", count=max(1, n_pushers)),),
                            object="b1", target="goal")])
    sim = WorldSim(m, seed=seed)
    for rid, _, _ in robots:
        assert sim.apply(Command(robot=rid, kind="push", task="p1", target="b1", x=15.0, y=6.0))
    return sim


def box_xy(sim: WorldSim) -> tuple[float, float]:
    b = next(o for o in sim.state().objects if o.id == "b1")
    return b.x, b.y


def mass_for(k: int, friction: float = 0.5) -> float:
    """A box whose friction force lies between (k-1) and k robots' force."""
    return (k - 0.5) * FORCE / (G * friction)


def test_one_robot_cannot_move_a_heavy_box_and_the_world_says_so():
    sim = push_sim(1, mass_for(2))
    sim.advance(20.0)
    x, y = box_xy(sim)
    assert abs(x - 8.0) < 0.25 and abs(y - 6.0) < 0.25  # at most the nudge of first contact
    events = sim.drain_task_events()
    states = [e.state for e in events]
    assert states[0] == "started"
    blocked = [e for e in events if e.state == "blocked"]
    assert blocked, states
    assert blocked[0].reqno == 2  # floor(1.5 F / F) + 1
    assert blocked[0].robots == ("r0",)
    assert "achieved" not in states


def test_two_robots_move_the_same_box_into_its_zone():
    sim = push_sim(2, mass_for(2))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=40.0)
    x, y = box_xy(sim)
    assert 14.0 <= x <= 16.0 and 5.0 <= y <= 7.0
    states = [e.state for e in sim.drain_task_events()]
    assert states.count("achieved") == 1 and states[0] == "started"


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(k=st.integers(2, 3), friction=st.sampled_from([0.3, 0.5, 0.8]))
def test_required_pushers_follow_from_friction(k: int, friction: float):
    """k-1 pushers leave the box where it is; k pushers move it (any friction coefficient)."""
    few = push_sim(k - 1, mass_for(k, friction), friction)
    few.advance(12.0)
    assert abs(box_xy(few)[0] - 8.0) < 0.3
    enough = push_sim(k, mass_for(k, friction), friction)
    enough.advance(12.0)
    assert box_xy(enough)[0] - 8.0 > 1.5


def test_blocked_clears_when_help_arrives():
    sim = push_sim(2, mass_for(2))
    sim.apply(Command(robot="r1", kind="stop"))  # r1 stays out: r0 alone cannot do it
    sim.advance(10.0)
    events = sim.drain_task_events()
    assert [e.state for e in events if e.state != "progress"] == ["started", "blocked"]
    sim.apply(Command(robot="r1", kind="push", task="p1", target="b1", x=15.0, y=6.0))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=40.0)
    after = sim.drain_task_events()
    assert after[0].state == "progress"  # blocked -> active again
    assert after[-1].state == "achieved" and set(after[-1].robots) == {"r0", "r1"}


def test_pushing_from_the_far_side_goes_around_the_box():
    """A pusher starting between the box and the goal must walk round to push it forward."""
    box = Box("b1", (8.0, 6.0), size=(0.6, 0.6), mass=2.0, friction=0.5)
    m = mission([("r0", PUSHER, (11.0, 6.0))], boxes=[box],
                zones=[Zone("goal", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("p1", "push", (role("push"),), object="b1", target="goal")])
    sim = WorldSim(m)
    sim.apply(Command(robot="r0", kind="push", task="p1", target="b1", x=15.0, y=6.0))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=40.0)


@pytest.mark.parametrize("kind", ["push"])
def test_unknown_box_is_refused(kind: str):
    sim = push_sim(1, 1.0)
    assert not sim.apply(Command(robot="r0", kind=kind, task="p1", target="nope", x=1, y=1))
    assert "unknown box" in sim.last_refusal["r0"]


def test_a_box_pushed_into_another_goes_round_it():
    """The box the pusher drives meets a box too heavy for it on the way: its pushers push it
    sideways for a while (world.pushing SIDESTEP_*) and then on, round the obstacle; before,
    the pusher pressed it into the other box for ever."""
    box = Box("b1", (6.0, 6.0), size=(0.6, 0.6), mass=mass_for(1))
    wall = Box("b2", (8.5, 6.0), size=(0.8, 0.8), mass=50.0)
    m = mission([("r1", PUSHER, (3.0, 6.0))], boxes=[box, wall],
                zones=[Zone("goal", Rect(12.0, 5.0, 14.0, 7.0))],
                tasks=[Task("p1", "push", (role("push"),), object="b1", target="goal")])
    sim = WorldSim(m, seed=0)
    assert sim.apply(Command(robot="r1", kind="push", task="p1", target="b1", x=13.0, y=6.0))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), 150.0)
    wx = next(o for o in sim.state().objects if o.id == "b2").x
    assert abs(wx - 8.5) < 0.2  # the obstacle stayed where it was


def test_a_box_is_achieved_at_its_goal_in_the_zone_not_where_it_crossed_the_edge():
    """Achieved as soon as its centre crossed the edge, each box stayed there, and a zone that
    several tasks fill was walled off: the next box's pushers could not reach its far face."""
    sim = push_sim(2, mass_for(2))  # goal (15, 6): the centre of the zone [14, 16] x [5, 7]
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=60.0)
    x, y = box_xy(sim)
    assert abs(x - 15.0) <= 0.15 and abs(y - 6.0) <= 0.15


def lone_push_past(other: Box, box_at=(8.0, 6.0), robot_at=(3.0, 6.0),
                   zone=Rect(14.0, 5.0, 16.0, 7.0)) -> WorldSim:
    """One pusher set to push a light box b1 to the centre of `zone`, box `other` lying there
    too (in its way or in the zone)."""
    box = Box("b1", box_at, size=(0.6, 0.6), mass=mass_for(1), friction=0.5)
    m = mission([("r0", PUSHER, robot_at)], boxes=[box, other], zones=[Zone("goal", zone)],
                tasks=[Task("p1", "push", (role("push"),), object="b1", target="goal")])
    sim = WorldSim(m, seed=0)
    x, y = zone.center
    assert sim.apply(Command(robot="r0", kind="push", task="p1", target="b1", x=x, y=y))
    return sim


def test_a_box_that_cannot_reach_its_goal_in_the_zone_is_achieved_where_it_rests():
    sim = lone_push_past(Box("w", (15.0, 6.0), size=(0.6, 1.6), mass=1000.0,  # on the goal
                             friction=0.5))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=90.0)
    x, y = box_xy(sim)
    assert 14.3 <= x <= 15.7 and 5.3 <= y <= 6.7


def test_pushers_strong_enough_together_but_not_all_at_the_box_sidestep_after_a_while():
    """Three 15 N pushers for a 36 N box, one of which cannot get to its slot: the two at the
    box are not enough, and the world said "blocked, 3 needed" to a coalition of three for ever
    (nine give-ups at 30 robots). Together they are enough, so after a while it is an obstacle
    case: the box is pushed across its way, as when strong pushers are stopped."""
    from missions.model import RobotType

    weak = RobotType("weak", {"push": 0.4}, speed=1.0, force=15.0, radius=0.2, mass=6.0)
    box = Box("b1", (8.0, 6.0), size=(0.6, 0.6), mass=36.0 / (G * 0.5), friction=0.5)
    robots = [("w0", weak, (6.5, 5.8)), ("w1", weak, (6.5, 6.2)), ("w2", weak, (2.0, 10.0))]
    pen = [Rect(1.2, 9.2, 2.8, 9.4), Rect(1.2, 10.6, 2.8, 10.8), Rect(1.2, 9.2, 1.4, 10.8),
           Rect(2.6, 9.2, 2.8, 10.8)]  # w2 is walled in: it never reaches the box
    m = mission(robots, boxes=[box], zones=[Zone("goal", Rect(14.0, 5.0, 16.0, 7.0))],
                obstacles=pen,
                tasks=[Task("p1", "push", (role("push", count=3),), object="b1", target="goal")])
    sim = WorldSim(m, seed=0)
    for rid, _, _ in robots:
        assert sim.apply(Command(robot=rid, kind="push", task="p1", target="b1", x=15.0, y=6.0))
    pushing = sim.controller.pushing
    sim.advance(10.0)
    assert "b1" not in pushing.sidestep  # (the third may still be on its way)
    sim.advance(15.0)
    assert "b1" in pushing.sidestep


def test_a_box_held_against_an_obstacle_a_little_over_its_zone_s_edge_is_achieved():
    """3 scouts pressed box-t7 against what lay in its zone with its edge a centimetre outside:
    it jittered in and out, every exit restarted its settling time, and it never counted."""
    # the wall's west face at 14.58: the box stops with its centre at 14.28, 2 cm short of
    # lying wholly in the zone [14, 16] x [5, 7]
    sim = lone_push_past(Box("w", (14.88, 6.0), size=(0.6, 1.6), mass=1000.0, friction=0.5))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=90.0), box_xy(sim)
    x, _ = box_xy(sim)
    assert 14.23 <= x < 14.3  # (not wholly inside: achieved by the slack)


def test_a_box_goes_round_another_box_lying_in_its_way_without_touching_it():
    """Pushed along the axis with more way to go, box-t4 ran into a box lying there and its
    three pushers were stuck for 60 s; the way along the other axis was open."""
    other = Box("w", (7.0, 8.0), size=(0.6, 0.6), mass=mass_for(1), friction=0.5)
    sim = lone_push_past(other, box_at=(12.0, 8.0), robot_at=(13.5, 8.0),
                         zone=Rect(1.0, 3.0, 3.0, 5.0))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=60.0), box_xy(sim)
    w = next(o for o in sim.state().objects if o.id == "w")
    assert abs(w.x - 7.0) < 0.02 and abs(w.y - 8.0) < 0.02


def test_three_scouts_bring_a_box_into_a_crowded_zone_past_a_box_at_its_edge():
    """box-t90 (50 robots): three 15 N scouts for a 36 N box; the third, alone in the second
    row, was sent behind the first while it stood behind the second, so it never pushed, and
    its slot-finding reset the stuck watch, so the box never sidestepped the box lying at the
    zone's edge either. 300 s lost over three coalitions. The geometry is that run's."""
    from missions.model import RobotType

    scout = RobotType("scout", {"camera": 1.0, "push": 0.4}, speed=1.0, force=15.0,
                      radius=0.2, mass=6.0)
    robots = [(f"s{i}", scout, p) for i, p in enumerate(((3.607, 10.586), (4.038, 10.181),
                                                          (4.047, 10.58)))]
    boxes = [Box("b1", (3.838, 11.081), size=(0.6, 0.6), mass=36.0 / (G * 0.5), friction=0.5),
             Box("b2", (2.004, 11.709), size=(0.6, 0.6), mass=7.34, friction=0.5)]
    m = mission(robots, boxes=boxes, zones=[Zone("west", Rect(0.0, 10.798, 3.152, 15.002))],
                size=(25.8, 25.8),
                tasks=[Task("p1", "push", (role("push", count=3),), object="b1", target="west")])
    sim = WorldSim(m, seed=0)
    for rid, _, _ in robots:
        assert sim.apply(Command(robot=rid, kind="push", task="p1", target="b1",
                                 x=1.226, y=11.675))
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=60.0), box_xy(sim)


def test_a_lone_pusher_of_the_last_row_takes_the_column_it_stands_behind():
    from world.pushing import _columns

    laterals = [-0.22, 0.22]
    assert _columns([(-0.9, 0.2, "r40")], laterals) == {"r40": 0.22}
    assert _columns([(-0.9, -0.3, "r40")], laterals) == {"r40": -0.22}
    # a full row keeps its order across the face: nobody swaps places
    assert _columns([(-0.5, 0.3, "a"), (-0.5, -0.1, "b")], laterals) == {"b": -0.22, "a": 0.22}
    assert _columns([(-0.9, 0.0, "x"), (-0.9, 0.1, "y")], [-0.4, 0.0, 0.4]) == \
        {"x": 0.0, "y": 0.4}  # (a short row: across the face, each to the nearest free column)


def test_a_pusher_flickering_in_and_out_of_contact_does_not_hold_off_the_sidestep():
    """The stuck watch counts from when the pushers were first strong enough at a box that
    does not move; one of them losing its slot for a moment restarted it, for good."""
    from world.pushing import SIDESTEP_AFTER, Pushing

    sim = push_sim(2, mass_for(2))
    pushing: Pushing = sim.controller.pushing
    bx = sim.bodies.boxes["b1"]
    group = list(sim.bodies.robots.values())
    pushing.faces["b1"] = 0
    row = [8.0, 6.0, 0.0, 0.0, 0.0]
    t = 0.0
    while t <= SIDESTEP_AFTER + 0.5 and "b1" not in pushing.sidestep:
        for i, rb in enumerate(group):  # the second flickers: in contact every other tick
            rb.pushing = i == 0 or int(t * 10) % 2 == 0
        pushing._watch(bx, row, group, t)
        t += 0.1
    assert "b1" in pushing.sidestep


def test_a_box_pushed_along_a_wall_on_a_turned_face_is_not_driven_into_the_wall():
    """box-t4 (30 robots): a box turned by 15 degrees, pushed west on its east face, travels
    15 degrees north of west; it ran along the north wall until it touched it, and then nobody
    could get behind its north face to push it south: four coalitions in turn gave it up, 500 s.
    A box is now kept a pusher's width from a wall its goal is not at. That run's geometry."""
    from missions.model import RobotType

    def kind(name: str, force: float, radius: float, speed: float) -> RobotType:
        return RobotType(name, {"push": 1.0}, speed=speed, force=force, radius=radius,
                         mass=10.0)

    robots = [("r7", kind("gripper", 25.0, 0.25, 0.8), (9.211, 17.962)),
              ("r20", kind("pusher", 30.0, 0.3, 0.6), (9.441, 18.575)),
              ("r27", kind("scout", 15.0, 0.2, 1.0), (9.765, 18.548))]
    boxes = [Box("b1", (8.793, 18.472), size=(0.6, 0.6), mass=7.34, friction=0.5),
             Box("b2", (6.99, 13.99), size=(0.6, 0.6), mass=7.34, friction=0.5),
             Box("b3", (4.96, 15.55), size=(0.6, 0.6), mass=2.45, friction=0.5)]
    m = mission(robots, boxes=boxes, zones=[Zone("west", Rect(0.0, 8.393, 2.411, 11.607))],
                size=(20.0, 20.0),
                tasks=[Task("p1", "push", (role("push", count=3),), object="b1", target="west")])
    sim = WorldSim(m, seed=0)
    sim.bodies.boxes["b1"].body.angle = -0.262
    for rid, _, _ in robots:
        assert sim.apply(Command(robot=rid, kind="push", task="p1", target="b1",
                                 x=0.5055, y=10.0))
    highest = 0.0

    def watch(s: WorldSim) -> bool:
        nonlocal highest
        highest = max(highest, box_xy(s)[1])
        return s.tasks.achieved("p1")

    assert sim.run_until(watch, timeout=150.0), box_xy(sim)
    assert highest < 20.0 - 0.42 - 0.5, highest  # (its bounding circle, a pusher's width)


def test_a_box_held_out_by_the_objects_of_a_full_zone_is_achieved_with_its_centre_in_it():
    """box-t17 (10 robots): a small zone holding five objects; the box, its centre in the
    zone but 0.19 m short of wholly in, pressed against a box lying there; six lone pushers
    in turn pushed it for 630 s and the run stalled. That run's geometry."""
    from missions.model import Item, RobotType
    from world.task_physics import EDGE_SETTLE_TIME

    pusher = RobotType("pusher", {"push": 1.0}, speed=0.6, force=30.0, radius=0.3, mass=15.0)
    boxes = [Box("b1", (1.776, 9.08), size=(0.6, 0.6), mass=2.45, friction=0.5),
             Box("b2", (1.261, 9.54), size=(0.6, 0.6), mass=7.34, friction=0.5),
             Box("b3", (0.707, 10.383), size=(0.6, 0.6), mass=4.89, friction=0.5)]
    items = [Item(i, p, mass=0.5, radius=0.1) for i, p in
             (("i1", (1.435, 10.105)), ("i2", (1.219, 10.136)), ("i3", (1.514, 10.116)))]
    m = mission([("r5", pusher, (2.055, 10.044))], boxes=boxes, items=items,
                zones=[Zone("west", Rect(0.0, 8.742, 1.887, 11.258))], size=(20.0, 20.0),
                tasks=[Task("p1", "push", (role("push"),), object="b1", target="west")])
    sim = WorldSim(m, seed=0)
    for bid, ang in (("b1", -0.246), ("b2", -0.476), ("b3", -1.746)):
        sim.bodies.boxes[bid].body.angle = ang
    assert sim.apply(Command(robot="r5", kind="push", task="p1", target="b1", x=0.5935, y=9.3))
    assert not sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=EDGE_SETTLE_TIME / 2)
    assert sim.run_until(lambda s: s.tasks.achieved("p1"), timeout=3 * EDGE_SETTLE_TIME), \
        box_xy(sim)

"""Giving up a stalled task (agent.watchdog): the bound, what counts as progress, the leave with
the world's reason, the penalty, backing away, and the team taking the task over."""

from __future__ import annotations

import math

from agent.core import DecisionCore
from agent.events import BodyUpdate, PeerJoined, PeerMessage, Start, Tick, WorldTask
from agent.execution import Body, Controller
from agent.watchdog import PROGRESS_MOVE, TRAVEL_ALLOWANCE, StallWatch, stall_bound
from missions.loader import loads_mission
from protocol.messages import Award, Command, Intent, Join, Leave, TaskEvent

from agent_kit import QUIET, bodies

CARRY = """
[mission]
id = "stall"
[arena]
size = [20, 10]
zones = [{id = "drop", rect = [17, 4, 19, 6]}]
[robot_types.mover]
capabilities = {grip = 1.0}
speed = 1.0
[[fleet.robots]]
id = "r1"
type = "mover"
pose = [1, 5, 0]
[[fleet.robots]]
id = "r2"
type = "mover"
pose = [12, 8, 0]
[[items]]
id = "can"
pos = [5, 5]
[[tasks]]
id = "c"
type = "carry"
reqcap = ["grip"]
object = "can"
target = "drop"
"""

MISSION = loads_mission(CARRY)
TASK = MISSION.task_by_id["c"]


def core(robot: str) -> tuple[DecisionCore, list]:
    c = DecisionCore(MISSION, robot, "dptss", QUIET)
    for r in MISSION.robots:
        if r.id != robot:
            c.handle(PeerJoined(0.0, r.id))
    return c, c.handle(Start(0.0))


# ------------------------------------------------------------------------- the watch alone


def ctl_at(goal: tuple[float, float]) -> Controller:
    ctl = Controller(MISSION, "r1", TASK)
    ctl.goal = goal
    return ctl


def test_the_bound_is_the_base_plus_twice_the_work_plus_the_drive() -> None:
    work = MISSION.task_end(TASK)[0] - MISSION.task_start(TASK)[0]  # metres at 1 m/s
    bound = stall_bound(MISSION, TASK, 1.0, 20.0, drive=4.0)
    assert math.isclose(bound, 20.0 + 2 * work + TRAVEL_ALLOWANCE * 4.0, rel_tol=1e-3)


def test_getting_closer_to_the_goal_is_progress_and_wandering_is_not() -> None:
    w = StallWatch(MISSION, 1.0, 20.0)
    ctl = ctl_at((10.0, 5.0))
    w.body("a", ctl, Body(0.0, 5.0), 0.0)
    due = w.due("a", TASK)
    w.body("a", ctl, Body(0.0, 6.0), 5.0)  # sideways: no closer
    w.body("a", ctl, Body(0.0, 4.0), 9.0)
    assert w.due("a", TASK) == due
    w.body("a", ctl, Body(PROGRESS_MOVE + 0.05, 5.0), 12.0)  # closer than ever
    assert w.due("a", TASK) > due
    assert w.idle_for("a", 12.0) == 0.0


def test_a_new_step_and_the_worlds_progress_reset_the_clock() -> None:
    w = StallWatch(MISSION, 1.0, 20.0)
    ctl = ctl_at((10.0, 5.0))
    w.body("a", ctl, Body(9.0, 5.0), 0.0)
    ctl.step = 1
    w.body("a", ctl, Body(9.0, 5.0), 30.0)
    assert w.idle_for("a", 30.0) == 0.0
    w.world("a", "progress", 0.2, 40.0)
    w.world("a", "progress", 0.205, 45.0)  # too small a rise to count
    assert w.idle_for("a", 45.0) == 5.0
    w.waiting("a", 50.0)  # waiting on others: the clock starts again
    assert w.idle_for("a", 50.0) == 0.0 and not w.stalled("a", TASK, 50.0)
    w.forget("a")
    assert w.due("a", TASK) == math.inf


# ------------------------------------------------------------------------- in the core


def run_stuck(c: DecisionCore, until: float) -> list:
    """A body that never moves from r1's start, ticking every sim second."""
    out = []
    for t in range(1, int(until) + 1):
        out += c.handle_many([BodyUpdate(float(t), 1.0, 5.0, 500.0),
                              Tick(float(t))])
    return out


def test_a_member_that_makes_no_progress_gives_the_task_up_and_backs_away() -> None:
    r1, first = core("r1")
    aw = [b for b in bodies(first, Award)]
    assert aw and aw[0].members[0].robot == "r1"  # the nearer robot takes it
    out = run_stuck(r1, 80)
    leaves = [b for b in bodies(out, Leave) if b.reason == "stalled"]
    assert len(leaves) == 1
    assert leaves[0].detail.startswith("no progress for ") and "from its goal" in leaves[0].detail
    assert "r1" in r1.b.tasks["c"].penalized
    cmds = bodies(out, Command)
    stop = next(i for i, cmd in enumerate(cmds) if cmd.kind == "stop")
    back = cmds[stop + 1]
    assert back.kind == "goto" and back.task == "" and back.x < 1.0  # away from the can


def test_the_world_s_reason_is_passed_on_and_an_empty_battery_named() -> None:
    r1, _ = core("r1")
    r1.handle(WorldTask(2.0, TaskEvent(task="c", state="interrupted", progress=0.0,
                                       detail="item dropped out of reach"), 2.0))
    out = run_stuck(r1, 80)
    (lv,) = [b for b in bodies(out, Leave) if b.reason == "stalled"]
    assert lv.detail.endswith("item dropped out of reach")
    r1, _ = core("r1")
    out = []
    for t in range(1, 81):
        out += r1.handle_many([BodyUpdate(float(t), 1.0, 5.0, 0.0, stopped=True), Tick(float(t))])
    (lv,) = [b for b in bodies(out, Leave) if b.reason == "stalled"]
    assert lv.detail.endswith("battery empty")
    assert not [cmd for cmd in bodies(out, Command) if cmd.kind == "goto" and not cmd.task]


def test_a_moving_member_is_never_stalled() -> None:
    r1, _ = core("r1")
    out = []
    for t in range(1, 5):  # drives to the can at 1 m/s
        out += r1.handle_many([BodyUpdate(float(t), 1.0 + t, 5.0, 500.0, moving=True),
                               Tick(float(t))])
    assert not [b for b in bodies(out, Leave)]


def test_the_team_takes_over_a_task_given_up_and_the_failed_robot_comes_last() -> None:
    r1, first = core("r1")
    r2, _ = core("r2")
    for b in bodies(first):
        if isinstance(b, (Intent, Award, Join)):
            r2.handle(PeerMessage(0.0, "r1", b))
    assert r2.b.live_coalition("c") is not None
    out = run_stuck(r1, 80)
    leave = next(b for b in bodies(out, Leave) if b.reason == "stalled")
    t = 80.0
    took = r2.handle_many([PeerMessage(t, "r1", leave), Tick(t)])
    assert "r1" in r2.b.tasks["c"].penalized
    assert [a.members[0].robot for a in bodies(took, Award)] == ["r2"]


MEET = """
[mission]
id = "meet"
[arena]
size = [20, 10]
[robot_types.walker]
capabilities = {x = 1.0}
speed = 1.0
[[fleet.robots]]
id = "r1"
type = "walker"
pose = [5, 5, 0]
[[fleet.robots]]
id = "r2"
type = "walker"
pose = [15, 5, 0]
[[tasks]]
id = "m"
type = "dwell"
reqcap = ["x"]
reqno = 2
location = [6, 5]
duration = 2
"""


def test_a_leader_disbands_a_coalition_whose_member_never_gets_ready():
    from protocol.messages import Auction, Bid

    m = loads_mission(MEET)
    r1 = DecisionCore(m, "r1", "dptss", QUIET)
    r1.handle(PeerJoined(0.0, "r2"))
    first = r1.handle(Start(0.0))
    (auction,) = bodies(first, Auction)
    out = r1.handle(PeerMessage(0.1, "r2", Bid(task="m", auction_id=auction.auction_id,
                                                role=0, cost=12.0)))
    (award,) = bodies(out, Award)
    assert {mb.robot for mb in award.members} == {"r1", "r2"}
    r1.handle(BodyUpdate(1.0, 6.0, 5.0, 500.0))  # r1 is there and ready; r2 never comes
    c = r1.b.live_coalition("m")
    due = r1.keeper.ready_due(c, "r2")
    assert due == c.since + QUIET.stall_after + TRAVEL_ALLOWANCE * 12.0
    early = r1.handle(Tick(due - 0.5))
    assert not [b for b in bodies(early, Leave)]
    late = r1.handle(Tick(due))
    (lv,) = [b for b in bodies(late, Leave)]
    assert lv.reason == "disband" and lv.detail.startswith("r2 not ready")
    assert r1.b.live_coalition("m") is None


def test_a_robot_that_gave_a_task_up_leaves_it_to_another_able_one_even_a_busy_one():
    """At 30 robots r8 gave up a push and took it again at once, four times over 400 s (every
    other pusher busy at that moment, so it was the soonest free one): the task waits for
    another able robot instead, and comes back to the failed one only when no other lives."""
    from agent.events import PeerLost
    from protocol.messages import Member

    m = loads_mission(CARRY.replace('[[tasks]]', '[[items]]\nid = "can2"\npos = [12, 9]\n'
                                    '[[tasks]]\nid = "d"\ntype = "carry"\nreqcap = ["grip"]\n'
                                    'object = "can2"\ntarget = "drop"\n\n[[tasks]]', 1))
    r1 = DecisionCore(m, "r1", "dptss", QUIET)
    r1.handle(PeerJoined(0.0, "r2"))
    first = r1.handle(Start(0.0))
    assert [a.task for a in bodies(first, Award)] == ["c"]
    r1.handle(PeerMessage(0.5, "r2", Award(task="d", auction_id="d.r2.1",
                                           members=(Member(robot="r2", role=0, cost=1.0),))))
    out = run_stuck(r1, 120)
    assert [b.auction_id for b in bodies(out, Leave) if b.reason == "stalled"] == ["c.r1.1"]
    assert [a.task for a in bodies(out, Award)] == []  # r2 is busy, but alive and able
    later = r1.handle(PeerLost(121.0, "r2"))
    for t in range(122, 140):
        later += r1.handle_many([BodyUpdate(float(t), 1.0, 5.0, 500.0), Tick(float(t))])
    assert "c" in [a.task for a in bodies(later, Award)]  # the only one left: it tries again


def test_blocked_with_enough_robots_at_it_is_an_obstruction_with_the_short_bound() -> None:
    w = StallWatch(MISSION, 1.0, 20.0)
    ctl = ctl_at((10.0, 5.0))
    w.body("a", ctl, Body(9.0, 5.0), 0.0)
    w.world("a", "started", 0.3, 0.0)
    full = w.due("a", TASK)
    assert full > 40.0
    w.world("a", "blocked", 0.3, 5.0, obstructed=False)  # too few: the leader recruits
    assert w.due("a", TASK) == full
    w.world("a", "blocked", 0.3, 6.0, obstructed=True)
    w.world("a", "progress", 0.305, 8.0)  # it jiggled: no progress, still obstructed
    w.world("a", "blocked", 0.3, 9.0, obstructed=True)  # (counted from the first report)
    assert w.due("a", TASK) == 26.0
    w.world("a", "progress", 0.5, 12.0)  # it moves again: the full bound, from now
    assert w.due("a", TASK) > 12.0 + 20.0 and w.idle_for("a", 12.0) == 0.0


def test_what_counts_as_an_obstruction() -> None:
    from agent.watchdog import is_obstruction

    def ev(state: str, reqno: int, robots: tuple[str, ...]) -> TaskEvent:
        return TaskEvent(task="c", state=state, progress=0.1, reqno=reqno, robots=robots)

    assert is_obstruction(ev("blocked", 2, ("r1", "r2")))
    assert is_obstruction(ev("blocked", 1, ("r1", "r2")))
    assert not is_obstruction(ev("blocked", 3, ("r1", "r2")))  # short of robots: recruit
    assert not is_obstruction(ev("blocked", 0, ("r1",)))
    assert not is_obstruction(ev("progress", 1, ("r1",)))


def _stalled_at(out_by_time: list[tuple[float, list]]) -> float:
    return next(t for t, out in out_by_time
                if any(b.reason == "stalled" for b in bodies(out, Leave)))


def test_a_member_the_world_says_is_obstructed_gives_up_after_stall_after() -> None:
    def run(blocked: bool) -> float:
        r1, _ = core("r1")
        if blocked:
            r1.handle(WorldTask(2.0, TaskEvent(task="c", state="blocked", progress=0.0, reqno=1,
                                               robots=("r1",), detail="can does not move"),
                                2.0))
        seen = []
        for t in range(1, 81):
            seen.append((float(t), r1.handle_many([BodyUpdate(float(t), 1.0, 5.0, 500.0),
                                                   Tick(float(t))])))
        return _stalled_at(seen)

    assert run(blocked=True) == 22.0  # the report at 2 s, plus stall_after
    assert run(blocked=False) > 40.0

"""Time in state, and stalls marked by the robots' own give-up bound (missions.timing)."""

from __future__ import annotations

from missions.timing import stall_bound
from monitor.clocks import Clocks, Member
from tests.monitor.statekit import smoke

M = smoke()
LOOK = M.task_by_id["look"]
END = M.task_end(LOOK)


def member(x: float, carrying: str = "") -> tuple[Member, ...]:
    return (Member("r3", (x, END[1]), carrying, 1.0),)


def stalled_at(c: Clocks, now: float) -> bool:
    quiet = c.without_progress("look", now)
    return quiet is not None and quiet > c.bound("look", member(0.0))


def test_the_bound_is_the_one_the_robots_give_up_by():
    c = Clocks(M)
    assert c.bound("look", member(0.0)) == stall_bound(M, LOOK, 1.0)
    slow = (Member("r3", END, "", 1.0), Member("r1", END, "", 0.25))
    assert c.bound("look", slow) == stall_bound(M, LOOK, 0.25) > stall_bound(M, LOOK, 1.0)


def test_no_progress_past_the_bound_is_a_stall_and_progress_resets_it():
    c = Clocks(M)
    bound = c.bound("look", member(0.0))
    c.working("look", "executing", 0.0, member(END[0] + 5.0), 10.0)
    c.working("look", "executing", 0.0, member(END[0] + 5.1), 10.0 + bound)
    assert not stalled_at(c, 10.0 + bound)
    assert stalled_at(c, 10.0 + bound + 1.0)
    # the world reports more of it done
    c.working("look", "executing", 0.5, member(END[0] + 5.1), 12.0 + bound)
    assert c.without_progress("look", 12.0 + bound) == 0.0
    # a member drives STALL_MOVE nearer the end than ever
    c.working("look", "executing", 0.5, member(END[0] + 4.7), 20.0 + bound)
    assert c.without_progress("look", 20.0 + bound) == 0.0
    # moving about without getting nearer is no progress
    c.working("look", "executing", 0.5, member(END[0] + 5.5), 30.0 + bound)
    c.working("look", "executing", 0.5, member(END[0] + 4.8), 40.0 + bound)
    assert c.without_progress("look", 40.0 + bound) == 20.0
    # picking something up
    c.working("look", "executing", 0.5, member(END[0] + 4.8, "can1"), 50 + bound)
    assert c.without_progress("look", 50.0 + bound) == 0.0


def test_time_in_state_restarts_at_each_change_and_leaving_work_forgets_progress():
    c = Clocks(M)
    c.task_state("look", "active", 1.0)
    c.task_state("look", "active", 5.0)
    assert c.task_since("look") == 1.0
    c.task_state("look", "executing", 6.0)
    c.working("look", "executing", 0.0, member(1.0), 6.0)
    assert c.task_since("look") == 6.0 and c.without_progress("look", 9.0) == 3.0
    c.task_state("look", "active", 10.0)
    assert c.without_progress("look", 11.0) is None
    c.robot_state("r1", "idle", 2.0)
    c.robot_state("r1", "idle", 3.0)
    c.robot_state("r1", "travelling", 4.0)
    assert c.robot_since("r1") == 4.0


def test_a_forming_coalition_stalls_only_when_every_member_is_on_it():
    from protocol.messages import RobotState, Status, WorldState
    from tests.monitor.statekit import Wire
    from tests.monitor.test_view import W0, scene

    state, wire = scene(), Wire()  # meet: forming, r1 (ready) and r3, whose status says nothing
    c = Clocks(state.mission)

    def world(t: float) -> None:
        state.on_message(wire.env("world", WorldState(time=t, speed=5.0, robots=(
            RobotState(id="r1", x=5.0, y=5.0, theta=0.0, battery=150.0),
            RobotState(id="r3", x=2.0, y=2.0, theta=0.0, battery=100.0))), t), W0 + t)
        c.observe(state)

    world(13.0)
    world(300.0)
    assert "meet" not in c.stalled(state)  # r3 is busy elsewhere: meet waits for it
    state.on_message(wire.env("r3", Status(robot="r3", x=2.0, y=2.0, theta=0.0, battery=100.0,
                                           state="travelling", task="meet", role=1), 300.0),
                     W0 + 300.5)
    world(301.0)
    bound = c.bound("meet", (c.member(state, "r1"), c.member(state, "r3")))
    world(301.0 + bound - 1.0)
    assert "meet" not in c.stalled(state)
    world(301.0 + bound + 1.0)  # nobody got nearer the meeting point
    assert "meet" in c.stalled(state)


def test_coalition_after_coalition_on_a_stuck_task_is_one_count_and_gaps_do_not_count():
    c = Clocks(M)
    near = member(END[0] + 0.5)
    c.working("look", "executing", 0.2, near, 10.0)
    c.working("look", "executing", 0.2, near, 40.0)  # 30 s, then the coalition gives up
    c.task_state("look", "active", 41.0)
    assert c.without_progress("look", 60.0) is None  # nobody on it: not counted
    c.task_state("look", "forming", 100.0)
    far = (Member("r1", (END[0] + 4.0, END[1]), "", 1.0),)
    c.working("look", "forming", 0.2, far, 100.0)  # the next one comes from afar
    c.working("look", "executing", 0.2, far, 110.0)  # back to execution: not a first
    c.working("look", "executing", 0.2, near, 130.0)  # as near as the last one got
    assert c.without_progress("look", 130.0) == 30.0 + 30.0
    c.working("look", "executing", 0.25, near, 131.0)  # the world: more of it done
    assert c.without_progress("look", 131.0) == 0.0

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
    c.executing("look", ("started", 0.0), member(END[0] + 5.0), frozenset(), 10.0)
    c.executing("look", ("started", 0.0), member(END[0] + 5.1), frozenset(), 10.0 + bound)
    assert not stalled_at(c, 10.0 + bound)
    assert stalled_at(c, 10.0 + bound + 1.0)
    # the world reports more of it done
    c.executing("look", ("progress", 0.5), member(END[0] + 5.1), frozenset(), 12.0 + bound)
    assert c.without_progress("look", 12.0 + bound) == 0.0
    # a member drives STALL_MOVE nearer the end than ever
    c.executing("look", ("progress", 0.5), member(END[0] + 4.7), frozenset(), 20.0 + bound)
    assert c.without_progress("look", 20.0 + bound) == 0.0
    # moving about without getting nearer is no progress
    c.executing("look", ("progress", 0.5), member(END[0] + 5.5), frozenset(), 30.0 + bound)
    c.executing("look", ("progress", 0.5), member(END[0] + 4.8), frozenset(), 40.0 + bound)
    assert c.without_progress("look", 40.0 + bound) == 20.0
    # picking something up
    c.executing("look", ("progress", 0.5), member(END[0] + 4.8, "can1"), frozenset(), 50 + bound)
    assert c.without_progress("look", 50.0 + bound) == 0.0


def test_time_in_state_restarts_at_each_change_and_leaving_execution_forgets_progress():
    c = Clocks(M)
    c.task_state("look", "active", 1.0)
    c.task_state("look", "active", 5.0)
    assert c.task_since("look") == 1.0
    c.task_state("look", "executing", 6.0)
    c.executing("look", ("started", 0.0), member(1.0), frozenset(), 6.0)
    assert c.task_since("look") == 6.0 and c.without_progress("look", 9.0) == 3.0
    c.task_state("look", "forming", 10.0)
    assert c.without_progress("look", 11.0) is None
    c.robot_state("r1", "idle", 2.0)
    c.robot_state("r1", "idle", 3.0)
    c.robot_state("r1", "travelling", 4.0)
    assert c.robot_since("r1") == 4.0

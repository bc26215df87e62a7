"""Why a robot is not working, in words an operator can act on.

Read from the monitor's picture (monitor.state): the robot's status, the live coalitions and
the tasks' display states; the agent does not say why it waits, so this is the monitor's
reading of the same facts the agent decides from.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from missions.roles import type_can_do

if TYPE_CHECKING:
    from .state import MissionState

BUSY = ("travelling", "executing", "auctioning", "bidding")
OPEN = ("active", "auctioned")
TAKEN = ("forming", "executing")


def idle_reason(state: "MissionState", robot: str, states: dict[str, str]) -> str:
    """Why `robot` is not working on a task now ("" when it is); `states` holds every task's
    display state (MissionState.task_states(), computed once per frame)."""
    r = state.robots[robot]
    if r.alive is False:
        return "dead"
    if r.alive is None:
        return "not heard from yet"
    if r.stopped:
        return "stopped by the world (a fault or an empty battery)"
    if r.state == "charging":
        return "recharging"
    if r.state == "boarded":
        return "riding on its carrier"
    if r.state in BUSY:
        return ""
    for c in state.coalitions:
        if robot in c.members and not c.executing:
            return _waiting_in(state, robot, c)
    if r.task and r.state != "idle":
        return ""
    mine = [t for t in state.mission.tasks
            if states[t.id] != "achieved" and type_can_do(state.mission, r.type, t)]
    if not mine:
        return "nothing left it can do"
    open_ = [t.id for t in mine if states[t.id] in OPEN]
    if open_:
        return f"deciding: {len(open_)} open task(s) it can do ({', '.join(open_[:3])})"
    waiting = sorted({d for t in mine if states[t.id] == "waiting"
                      for d in t.deps if states[d] != "achieved"})
    if waiting and all(states[t.id] not in TAKEN for t in mine):
        return "its tasks wait on " + ", ".join(waiting[:3]) + (" ..." if len(waiting) > 3
                                                               else "")
    if waiting:
        return "the tasks it can do are taken; the rest wait on " + ", ".join(waiting[:3])
    return "the tasks it can do are taken by others"


def _waiting_in(state: "MissionState", robot: str, c) -> str:
    """A member of a coalition that has not started: what it waits for."""
    need = state.tasks[c.task].reqno
    if len(c.members) < need:
        return f"{c.task}: {len(c.members)}/{need} robots, recruiting"
    late = sorted(m for m in c.members if m not in c.ready and m != robot)
    if late:
        return f"{c.task}: waiting for {', '.join(late[:3])} to be in place"
    return f"{c.task}: waiting for the start"

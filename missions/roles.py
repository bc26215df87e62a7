"""Who can fill which role of a task: the rules every strategy, the auctioneer and the monitor
apply alike (agent/ and monitor/ may not import each other; both import missions/).

A robot fills a role when its type has every capability the role asks for (a rating above 0).
Where several roles compete for the same robots, the scarcest role (the fewest robots able to
fill it) is served first, and ties go to the lower robot id (protocol.order).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from protocol.messages import Role

from .model import Mission, Task


def fills(mission: Mission, robot: str, role: Role) -> bool:
    return mission.robot_type(robot).has_all(role.caps)


def first_role(mission: Mission, robot: str, roles: Sequence[Role]) -> int:
    """The first of `roles` the robot can fill, -1 when none."""
    rt = mission.robot_type(robot)
    for i, role in enumerate(roles):
        if rt.has_all(role.caps):
            return i
    return -1


def type_can_do(mission: Mission, robot_type: str, task: Task) -> bool:
    """A robot of that type fills at least one of the task's roles."""
    rt = mission.robot_types[robot_type]
    return any(rt.has_all(role.caps) for role in task.roles)


def suitable_robots(mission: Mission, roles: Sequence[Role], robots: Iterable[str]) -> set[str]:
    """The robots that fill at least one of `roles`."""
    return {r for r in robots if any(mission.robot_type(r).has_all(ro.caps) for ro in roles)}


def scarcest_first(mission: Mission, roles: Sequence[Role], robots: Iterable[str]) -> list[int]:
    """Role indices, the role the fewest of `robots` can fill first (stable among equals)."""
    pool = list(robots)
    return sorted(range(len(roles)), key=lambda i: sum(
        mission.robot_type(r).has_all(roles[i].caps) for r in pool))


def assign_roles(mission: Mission, task: Task, members: Sequence[str]
                 ) -> list[tuple[str, int]] | None:
    """Give each of `members` (in their order) a role of `task` it can fill, scarcest roles
    first; None when some role cannot be filled."""
    left = list(members)
    out: list[tuple[str, int]] = []
    for i in scarcest_first(mission, task.roles, members):
        role = task.roles[i]
        cands = [r for r in left if mission.robot_type(r).has_all(role.caps)][:role.count]
        if len(cands) < role.count:
            return None
        for r in cands:
            left.remove(r)
            out.append((r, i))
    return out

"""The auctioneer's side of a contract-net round (DPTSS §IV-C).

A round collects bids and explicit no-bids from every suitable robot alive; it closes as soon as
all have answered, or at its deadline, and awards the cheapest set of robots that fills every
role (scarcest role first, ties to the lower robot id).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from missions.model import Mission, Task
from missions.roles import scarcest_first
from protocol.messages import Member, Role

from .coalition import robot_sort_key


@dataclass
class Round:
    task: str
    auction_id: str
    roles: tuple[Role, ...]
    role_map: tuple[int, ...]  # auction role i -> index of that role in the task
    deadline: float
    expected: set[str]  # suitable robots alive when the round opened
    recruit: bool = False  # filling the missing roles of a live coalition
    members: frozenset[str] = frozenset()  # a recruited coalition's members: not candidates
    bids: dict[str, float] = field(default_factory=dict)
    answered: set[str] = field(default_factory=set)

    def record_bid(self, robot: str, cost: float) -> None:
        self.bids[robot] = cost
        self.answered.add(robot)

    def record_no_bid(self, robot: str) -> None:
        self.bids.pop(robot, None)
        self.answered.add(robot)

    def complete(self, alive: set[str]) -> bool:
        return (self.expected & alive) <= self.answered

    def award(self, mission: Mission, alive: set[str]) -> list[Member] | None:
        """Cheapest bidders per role; None when some role cannot be filled."""
        bidders = {r: c for r, c in self.bids.items() if r in alive and r not in self.members}
        order = scarcest_first(mission, self.roles, bidders)
        used: set[str] = set()
        members: list[Member] = []
        for i in order:
            role = self.roles[i]
            cands = sorted((r for r in bidders
                            if r not in used and mission.robot_type(r).has_all(role.caps)),
                           key=lambda r: (bidders[r], robot_sort_key(r)))
            if len(cands) < role.count:
                return None
            for r in cands[:role.count]:
                used.add(r)
                members.append(Member(robot=r, role=self.role_map[i], cost=bidders[r]))
        return sorted(members, key=lambda mb: robot_sort_key(mb.robot))


def missing_roles(task: Task, missing: list[int]) -> tuple[tuple[Role, ...], tuple[int, ...]]:
    """Roles (with the missing counts) to recruit for, and their indices in the task."""
    roles, idx = [], []
    for i, n in enumerate(missing):
        if n > 0:
            roles.append(Role(caps=task.roles[i].caps, count=n))
            idx.append(i)
    return tuple(roles), tuple(idx)

"""Coalitions as every robot believes them, with their states as a table of allowed transitions.

A coalition is born from an `Award`, grows with `Join`s, is ready when every member announced
`ready`, executes from the synchronised start until the world reports the task achieved, and
may fall below its requirement (a member lost or left), in which case it recruits for a bounded
time and then disbands (docs/architecture.md §5 contingencies).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol.order import robot_sort_key  # (re-exported: the agent's modules import it here)

# state -> states it may move to. `done` and `disbanded` are terminal.
TRANSITIONS: dict[str, tuple[str, ...]] = {
    "awarded": ("assembling", "executing", "short", "disbanded", "done"),
    "assembling": ("executing", "short", "disbanded", "done"),
    "executing": ("short", "done", "disbanded"),
    "short": ("assembling", "executing", "disbanded", "done"),
    "done": (),
    "disbanded": (),
}
LIVE_STATES = ("awarded", "assembling", "executing", "short")


class TransitionError(RuntimeError):
    """A coalition was moved along a transition the table does not allow (a bug in the core)."""


@dataclass
class Coalition:
    task: str
    auction_id: str
    leader: str  # a member (the auctioneer if awarded); recruits when the coalition falls short
    members: dict[str, int]  # robot -> role index
    costs: dict[str, float] = field(default_factory=dict)
    joined: set[str] = field(default_factory=set)
    ready: set[str] = field(default_factory=set)
    left: set[str] = field(default_factory=set)  # members removed from it (left, lost)
    state: str = "awarded"
    since: float = 0.0  # time of the last state change
    formed_at: float = 0.0
    started_at: float = -1.0
    short_since: float = -1.0

    def move(self, state: str, now: float) -> None:
        if state == self.state:
            return
        if state not in TRANSITIONS[self.state]:
            raise TransitionError(f"coalition {self.auction_id} for {self.task}: "
                                  f"{self.state} -> {state} not allowed")
        self.state = state
        self.since = now
        if state == "executing" and self.started_at < 0:
            self.started_at = now
        if state == "short":
            self.short_since = now

    @property
    def live(self) -> bool:
        return self.state in LIVE_STATES

    def role_counts(self, n_roles: int) -> list[int]:
        counts = [0] * n_roles
        for role in self.members.values():
            if 0 <= role < n_roles:
                counts[role] += 1
        return counts

    def missing(self, required: list[int]) -> list[int]:
        """Per role, how many members are still missing to meet `required`."""
        have = self.role_counts(len(required))
        return [max(0, r - h) for r, h in zip(required, have)]

    def complete(self, required: list[int]) -> bool:
        return not any(self.missing(required))

    def all_ready(self) -> bool:
        return bool(self.members) and self.ready.issuperset(self.members)

    def remove(self, robot: str) -> None:
        if robot in self.members:
            self.left.add(robot)
        self.members.pop(robot, None)
        self.costs.pop(robot, None)
        self.joined.discard(robot)
        self.ready.discard(robot)


def auction_order(cost: float, auctioneer: str) -> tuple[float, str]:
    """Conflict rule for two auctions of one task: lower cost wins, then lower robot id
    (docs/protocol.md §7)."""
    return (round(cost, 9), robot_sort_key(auctioneer))


"""Robot losses held through a cut of our own link (docs/architecture.md §9; docs/runtime.md
and docs/monitor.md, "Link cuts").

When a node's own link to the router drops (a lease lost under load, a router restart), every
liveliness token vanishes for it at once, the world's among them, in no particular order and
over a few polls; they come back one by one when the link does. Taken as deaths, those losses
would free the tasks of a whole team that is still working. The agent runtime and the
monitor's reducer hold them by this one rule:

- the world's token gone is a cut (the world is the one process the fault model does not lose);
- a robot's loss during a cut is held, and so is one that came just before the world's (in the
  owner's window, below), unless the owner knows it is a death (`certain`: the monitor knows
  which robots the run killed);
- held losses wait for the world's return however long it stays away (nothing is executed
  without the world, and counting them after 10 s freed the tasks of robots working them),
  then `rejoin_settle` for the robots' tokens to follow (`answered_settle` for those that
  answered a snapshot read on the world's return: they are alive), and are dropped for each
  robot that came back.

The window in which a loss outside a cut may still turn out to be one of its losses is where
the two owners differ, each for its own reason:

- with `grace` (the monitor, 0.3 s) the holder keeps such a loss pending until the link shows
  it works (`settle(linked=True)`: a message, a whole liveliness answer) or `grace` passes,
  held if the world's token goes meanwhile; a flap within it is dropped. The monitor writes
  deaths into the run's log, where a false one reads as tasks freed and never reassigned, and
  the world's loss may come a poll after the robots';
- without (the agent) a loss outside a cut is the owner's at once: its core hears a death in
  arrival order, before what the peers did about it, and the owner gives back (`hold`) those
  of the loop turn in which the world's token vanished.

Pure: wall times are passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

EPS = 1e-9  # wall s: bounds reached by sums of float wall times count as reached

Note = dict[str, object]  # whatever the owner wants back with a loss (the monitor's extras)


def _never(node: str) -> bool:
    return False


class LinkCutHolder:
    """Which robot losses count now, and which wait for a cut to end.

    Args:
        rejoin_settle: wall s after the world's return before the held losses count.
        answered_settle: ... for robots that answered a snapshot read since (`answered`);
            None: as `rejoin_settle`.
        grace: wall s a loss outside a cut stays pending; None: not kept (the owner acts).
        certain: robots whose loss is a death whatever the link does.
    """

    def __init__(self, *, rejoin_settle: float, answered_settle: float | None = None,
                 grace: float | None = None, certain: Callable[[str], bool] = _never) -> None:
        self.rejoin_settle = rejoin_settle
        self.answered_settle = rejoin_settle if answered_settle is None else answered_settle
        self.grace, self.certain = grace, certain
        self._held: dict[str, Note] = {}
        self._pending: list[tuple[str, Note]] = []
        self._pending_since = 0.0  # wall time of the oldest pending loss
        self._cut_since: float | None = None  # wall time the world's token vanished
        self._back_at = -math.inf  # wall time it came back after the last cut
        self._answered: set[str] = set()

    @property
    def cut(self) -> bool:
        """True while the world's token is gone."""
        return self._cut_since is not None

    @property
    def holding(self) -> tuple[str, ...]:
        """The robots whose losses are held, in id order."""
        return tuple(sorted(self._held))

    @property
    def settling(self) -> bool:
        """True when held losses wait only for time to pass (the world is back)."""
        return bool(self._held) and self._cut_since is None

    def lost(self, node: str, wall: float, note: Note | None = None) -> bool:
        """A robot's token vanished at `wall`. True: held (a cut is on); False: pending (with
        a grace) or, without one, the owner's to count at once."""
        if self._cut_since is not None and not self.certain(node):
            self._held.setdefault(node, note or {})
            return True
        if self.grace is not None:
            if not self._pending:
                self._pending_since = wall
            self._pending.append((node, note or {}))
        return False

    def hold(self, node: str, note: Note | None = None) -> None:
        """A loss the owner counted at once turns out to have come with the world's."""
        self._held.setdefault(node, note or {})

    def returned(self, node: str) -> bool:
        """A robot's token came back. True when a loss of it was held or pending: it never
        died, there is nothing to undo."""
        if self._held.pop(node, None) is not None:
            return True
        if any(n == node for n, _ in self._pending):
            self._pending = [(n, e) for n, e in self._pending if n != node]
            return True
        return False

    def world_lost(self, wall: float) -> None:
        """The world's token vanished: a cut; the pending losses came with it."""
        self._cut_since = wall
        kept = []
        for node, note in self._pending:
            if self.certain(node):
                kept.append((node, note))
            else:
                self._held.setdefault(node, note)
        self._pending = kept

    def world_back(self, wall: float) -> bool:
        """The world's token came back; True when that ended a cut."""
        if self._cut_since is None:
            return False
        self._cut_since, self._back_at = None, wall
        return True

    def answered(self, nodes: Iterable[str]) -> None:
        """These robots answered a snapshot read on the world's return: alive, whether or
        not their tokens are back yet (at 50 robots tokens took seconds to follow)."""
        self._answered = set(nodes)

    def settle(self, wall: float, *, linked: bool = False) -> list[tuple[str, Note]]:
        """The losses that count now, in order: the pending ones once `linked` or past their
        grace, then the held ones (in id order) once the cut is over and settled."""
        due: list[tuple[str, Note]] = []
        grace = self.grace if self.grace is not None else 0.0  # (nothing pends without one)
        if self._pending and (linked or wall - self._pending_since >= grace - EPS):
            due, self._pending = self._pending, []
        if not self.settling:
            return due
        since = wall - self._back_at
        if since < self.rejoin_settle - EPS:
            return due  # the robots' tokens come back one by one after the world's
        late = since >= self.answered_settle - EPS
        for node in sorted(self._held):
            if node not in self._answered or late:
                due.append((node, self._held.pop(node)))
        return due

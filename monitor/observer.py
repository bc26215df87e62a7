"""A silent listener's view of a run: protocol traffic and liveliness in, event records out.

Pure (time is passed in), shared by the monitor process and by `muster sim`, so a simulated run
and a real one produce the same event log for the same happenings, and one invariant checker
reads both (monitor.invariants).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from protocol.messages import Auction, Award, Body, Join, Leave, TaskEvent

from .events import EventLog


@dataclass
class _Coalition:
    task: str
    auction_id: str
    leader: str
    members: set[str]
    executing: bool = False
    closed: bool = False


@dataclass
class Observer:
    log: EventLog
    robots: tuple[str, ...] = ()
    messages: Counter[str] = field(default_factory=Counter)
    coalitions: dict[str, _Coalition] = field(default_factory=dict)  # auction id -> coalition
    achieved: dict[str, float] = field(default_factory=dict)
    freed: dict[str, float] = field(default_factory=dict)  # task -> time its coalition lost a robot
    alive: set[str] = field(default_factory=set)
    dead: set[str] = field(default_factory=set)
    reallocations: int = 0

    def on_message(self, t: float, sender: str, body: Body) -> None:
        self.messages[body.TYPE] += 1
        match body:
            case Auction() if not body.cancel:
                self.log.add(t, "auction", task=body.task, auction_id=body.auction_id,
                             auctioneer=sender)
            case Award():
                self._award(t, sender, body)
            case Join():
                self.log.add(t, "join", task=body.task, auction_id=body.auction_id,
                             robot=sender, ready=body.ready)
            case Leave():
                self._leave(t, sender, body)
            case TaskEvent():
                self._task_event(t, body)
            case _:
                pass

    def on_liveliness(self, t: float, node: str, alive: bool) -> None:
        if node not in self.robots:
            return
        if alive:
            if node not in self.alive:
                self.alive.add(node)
                self.log.add(t, "robot_alive", robot=node)
            return
        if node in self.alive:
            self.alive.discard(node)
            self.dead.add(node)
            self.log.add(t, "robot_dead", robot=node)
            for c in self._live():
                if node in c.members:
                    c.members.discard(node)
                    if c.task not in self.achieved:
                        self.freed.setdefault(c.task, t)

    def killed(self, t: float, robot: str) -> None:
        """A fault was injected (SIGKILL, sim kill): recorded before its death is observed."""
        self.log.add(t, "robot_killed", robot=robot)

    # ---------------------------------------------------------------- internals
    def _live(self) -> list[_Coalition]:
        return [c for c in self.coalitions.values() if not c.closed]

    def _current(self, task: str) -> list[_Coalition]:
        return [c for c in self._live() if c.task == task]

    def _award(self, t: float, sender: str, aw: Award) -> None:
        members = {m.robot for m in aw.members}
        self.log.add(t, "award", task=aw.task, auction_id=aw.auction_id, auctioneer=sender,
                     members=sorted(members))
        current = [c for c in self._current(aw.task) if sender in c.members]
        if current:  # a leader's recruit round: the same coalition, grown
            current[0].members |= members
        else:
            self.coalitions[aw.auction_id] = _Coalition(aw.task, aw.auction_id, sender, members)
        if aw.task in self.freed and aw.task not in self.achieved:
            freed_at = self.freed.pop(aw.task)
            self.reallocations += 1
            aid = current[0].auction_id if current else aw.auction_id
            self.log.add(t, "reassigned", task=aw.task, auction_id=aid, robots=sorted(members),
                         freed_at=freed_at)

    def _leave(self, t: float, sender: str, lv: Leave) -> None:
        c = self.coalitions.get(lv.auction_id)
        if c is None or c.closed:
            return
        self.log.add(t, "leave", task=lv.task, auction_id=lv.auction_id, robot=sender,
                     reason=lv.reason)
        if lv.reason in ("disband", "timeout", "withdrawn") and sender == c.leader:
            self._close(t, c, f"coalition {lv.reason}")
            if lv.task not in self.achieved:
                self.freed.setdefault(lv.task, t)
            return
        c.members.discard(sender)
        if not c.members:
            self._close(t, c, "coalition empty")

    def _close(self, t: float, c: _Coalition, reason: str) -> None:
        if c.executing:
            self.log.add(t, "task_interrupted", task=c.task, auction_id=c.auction_id,
                         robots=sorted(c.members), reason=reason)
        c.closed = True

    def _task_event(self, t: float, ev: TaskEvent) -> None:
        working = set(ev.robots)
        if ev.state in ("started", "progress", "achieved"):
            for c in self._current(ev.task):
                if not c.executing and (c.members & working or not working):
                    c.executing = True
                    self.log.add(t, "task_started", task=ev.task, auction_id=c.auction_id,
                                 robots=sorted(c.members))
        if ev.state == "achieved" and ev.task not in self.achieved:
            self.achieved[ev.task] = t
            self.freed.pop(ev.task, None)
            self.log.add(t, "task_achieved", task=ev.task, robots=sorted(working))
            for c in self._current(ev.task):
                c.closed = True
        elif ev.state == "achieved":  # a second achievement: recorded for the checker to see
            self.log.add(t, "task_achieved", task=ev.task, robots=sorted(working))

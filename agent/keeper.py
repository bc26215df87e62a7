"""The coalition keeper: what this robot believes about every coalition, and the rules that
change it (DPTSS §IV-C, docs/architecture.md §5): awards that form or complete a coalition,
joins and leaves, the synchronised start, members lost, the conflict rule when two coalitions
hold one task, and, as leader, recruiting for a short coalition, disbanding after the bounded
wait and redistributing a task over its time limit (HETERO §4.1). Every state change goes
through `Coalition.move`. Part of the decision core (agent.core); its own members' execution
is the crew's (agent.crew).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from missions.timing import TRAVEL_ALLOWANCE
from protocol.messages import Award, Join, Leave

from .beliefs import TaskState
from .coalition import Coalition, robot_sort_key

WINDOW_EPS = 1e-9  # sim s: a wake-up at a window's start finds it open

if TYPE_CHECKING:
    from .core import DecisionCore

EARLY_KEEP = 30.0  # sim s a join or leave waits for the award it overtook


def coalition_order(c: Coalition) -> tuple[float, str]:
    """Conflict rule between two coalitions for one task: the cheaper (its slowest member's
    cost) wins, then the lower leader id."""
    return (round(max(c.costs.values(), default=0.0), 9), robot_sort_key(c.leader))


class Keeper:
    def __init__(self, core: "DecisionCore") -> None:
        self.core = core
        # Joins and leaves that overtook their award (another path): auction id -> (when the
        # first came, the messages), replayed when the award arrives, forgotten EARLY_KEEP s
        # later if it never does (its auctioneer died, or it was for a round we missed).
        self.early: dict[str, tuple[float, list[tuple[str, Join | Leave]]]] = {}
        # task -> a coalition of others that lost a conflict in our view only: if the winner
        # turns out to be gone (its member's death reached us after the loser's award), the
        # loser is the one working.
        self.shadowed: dict[str, Coalition] = {}
        # coalition id -> members we removed from it because their token vanished: one of
        # them back with a snapshot that still holds it was cut off, not dead (back_in)
        self.lost_from: dict[str, set[str]] = {}

    # ------------------------------------------------------------------ awards
    def apply_award(self, sender: str, aw: Award) -> None:
        k = self.core
        b = k.b
        if aw.task not in b.tasks or b.achieved(aw.task):
            return
        if not aw.coalition and b.known_coalition(aw.auction_id):
            return  # a copy of an award we already applied
        b.drop_auction(aw.task, aw.auction_id)
        if k.bidder.pending and k.bidder.pending[1] == aw.auction_id:
            k.bidder.pending = None
        members = {m.robot: m.role for m in aw.members if m.robot in b.alive}
        if not members:
            return  # it reached us after all its members died: nobody holds the task
        costs = {m.robot: m.cost for m in aw.members}
        grown = b.coalitions.get(aw.coalition) if aw.coalition else None
        if grown is not None and grown.live:  # a leader's recruits complete its coalition
            for rb, role in members.items():
                if rb not in grown.members:
                    grown.members[rb] = role
                    grown.costs[rb] = costs.get(rb, 0.0)
            grown.leader = sender
            if grown.state == "short" and grown.complete(k.required(aw.task)):
                grown.move("assembling", k.now)
            c = grown
            if k.me in c.members and k.me in c.ready and c.auction_id in k.crew.controllers:
                k.crew.say_ready(c)  # the newcomers could not hear our earlier ready
        elif aw.coalition and b.known_coalition(aw.coalition):
            return  # completes a coalition that is gone already
        else:
            cid = aw.coalition or aw.auction_id  # (recruits for one we never heard of: adopt it)
            # The leader recruits, disbands and enforces time limits, so it must be a member:
            # an auctioneer that did not award itself hands that to the lowest member id.
            leader = sender if sender in members else min(members, key=robot_sort_key)
            c = Coalition(aw.task, cid, leader=leader, members=members, costs=costs,
                          since=k.now, formed_at=k.now)
            if not c.complete(k.required(aw.task)):
                c.move("short", k.now)  # a member died while the award was on its way
            b.coalitions[cid] = c
            for other in [o for o in b.coalitions_for(aw.task) if o is not c]:
                loser = c if self.conflict_key(c) > self.conflict_key(other) else other
                if k.me not in loser.members:
                    self.shadowed[aw.task] = loser
                self.disband(loser, reason="withdrawn", announce=k.me in loser.members)
                if loser is c:
                    k.cls.touch(aw.task)
                    return
        b.version += 1
        k.cls.touch(aw.task)
        if k.me in c.members and c.auction_id not in k.crew.controllers:
            k.crew.join(c)
        for early_sender, msg in self.early.pop(c.auction_id, (0.0, []))[1]:
            if isinstance(msg, Join):
                self.on_join(early_sender, msg)
            else:
                self.on_leave(early_sender, msg)
        self.maybe_start(c)

    def conflict_key(self, c: Coalition) -> tuple:
        """Two coalitions for one task: one the world saw working wins (never withdraw robots
        that hold the object), then `coalition_order`."""
        working = set(self.core.b.tasks[c.task].world_robots)
        return (0 if c.state == "executing" and working & c.members.keys() else 1,
                *coalition_order(c))

    # ------------------------------------------------------------------ joins and leaves
    def on_join(self, sender: str, j: Join) -> None:
        k = self.core
        c = k.b.coalitions.get(j.auction_id)
        if c is None and j.auction_id not in k.b.ended:
            # overtook its award (another sender, another path): replay it once that arrives
            self.early.setdefault(j.auction_id, (k.now, []))[1].append((sender, j))
            return
        if c is None or not c.live or sender not in c.members:
            return
        if sender not in c.joined and k.me in c.ready and c.auction_id in k.crew.ready_said:
            # It listens to the task's joins since before it joined, but perhaps not since
            # before our ready went out: say it again, once, for it.
            k.crew.say_ready(c)
        c.joined.add(sender)
        if j.ready:
            c.ready.add(sender)
        if c.state == "awarded":
            c.move("assembling", k.now)
        self.maybe_start(c)

    def maybe_start(self, c: Coalition) -> None:
        """Synchronised start: the task begins once every role is filled and present."""
        k = self.core
        if not c.live:
            return
        # A coalition whose task the world already saw started (it lost a member and recruited)
        # resumes as soon as it is complete again: a late joiner cannot have heard the original
        # members' ready announcements, and need not wait for them.
        if c.state != "executing" and (c.all_ready() or k.b.tasks[c.task].started_at >= 0) \
                and c.complete(k.required(c.task)) and self.window_open(c.task):
            c.move("executing", k.now)
            k.b.version += 1
        if c.state == "executing" and k.me in c.members:
            k.crew.start(c)

    def start_due(self) -> None:
        """Coalitions of ours that wait, complete and ready, for their task's window start."""
        for c in list(self.core.my_coalitions()):
            if c.state != "executing" and self.core.b.tasks[c.task].task.window is not None:
                self.maybe_start(c)

    def withdraw_closed(self, tasks: set[str]) -> None:
        """Optional tasks that can no longer happen (missions.optional): our coalitions for
        them that have not started withdraw (a reminder whose game began reminds nobody)."""
        k = self.core
        for c in list(k.my_coalitions()):
            if c.task in tasks and c.state != "executing" and k.b.tasks[c.task].started_at < 0:
                self.disband(c, reason="withdrawn", announce=True, detail="closed")

    def window_open(self, task: str) -> bool:
        """A task with a window starts at its earliest start, not before (a user available
        from then): a coalition there sooner waits, ready, as for a late member."""
        w = self.core.b.tasks[task].task.window
        return w is None or self.core.now >= w[0] - WINDOW_EPS

    def on_leave(self, sender: str, lv: Leave) -> None:
        k = self.core
        c = k.b.coalitions.get(lv.auction_id)
        if c is None and lv.auction_id and lv.auction_id not in k.b.ended:
            self.early.setdefault(lv.auction_id, (k.now, []))[1].append((sender, lv))
            return
        if c is None or not c.live:
            return
        if lv.reason in ("disband", "timeout") and sender == c.leader:
            if lv.reason == "timeout":
                k.b.penalize(c.task, c.members)
            self.disband(c, reason=lv.reason, announce=False)
        elif sender in c.members:
            if lv.reason == "stalled":  # it failed this task: others come first
                k.b.penalize(c.task, (sender,))
            self.remove_member(c, sender)

    def expire_early(self) -> None:
        """Early joins and leaves whose award never came go."""
        k = self.core
        if self.early:
            for aid in [a for a, (at, _) in self.early.items() if k.now - at > EARLY_KEEP]:
                del self.early[aid]

    # ------------------------------------------------------------------ members and ends
    def remove_member(self, c: Coalition, robot: str) -> None:
        k = self.core
        c.remove(robot)
        if robot == k.me:
            k.crew.drop(c)
        if not c.members:
            c.move("disbanded", k.now)
            if not self.restore_shadowed(c.task):
                self.release_if_abandoned(c)
        else:
            if c.leader not in c.members:
                c.leader = min(c.members, key=robot_sort_key)
            if not c.complete(k.required(c.task)):
                c.move("short", k.now)
        k.b.version += 1
        k.cls.touch(c.task)

    def peer_lost(self, node: str) -> None:
        """A member's token vanished: it is out of every coalition we know it in."""
        for c in list(self.core.b.coalitions.values()):
            if c.live and node in c.members:
                self.lost_from.setdefault(c.auction_id, set()).add(node)
                self.remove_member(c, node)

    def restore_shadowed(self, task_id: str) -> bool:
        """The coalition that won a conflict in our view died out: bring back the one it beat
        (its robots never heard of our verdict and went on), if they are alive."""
        k = self.core
        old = self.shadowed.pop(task_id, None)
        if old is None or k.b.achieved(task_id) or k.b.live_coalition(task_id):
            return False
        members = {r: role for r, role in old.members.items() if r in k.b.alive}
        working = set(k.b.tasks[task_id].world_robots) & members.keys()
        if not working:  # only the world's word shows they went on (or they withdrew)
            self.shadowed[task_id] = old
            return False
        c = Coalition(task_id, old.auction_id, leader=min(members, key=robot_sort_key),
                      members=members, costs=dict(old.costs), since=k.now,
                      formed_at=old.formed_at, joined=set(old.joined) & members.keys(),
                      ready=set(old.ready) & members.keys())
        c.move("executing", k.now)
        if not c.complete(k.required(task_id)):
            c.move("short", k.now)
        k.b.ended.discard(old.auction_id)
        k.b.coalitions[old.auction_id] = c
        k.b.version += 1
        k.cls.touch(task_id)
        return True

    def release_if_abandoned(self, c: Coalition) -> None:
        """No coalition left for a task the world saw started: it is free to plan again,
        unless the world last saw live robots work it that were not in the coalition that
        ended (a coalition we never heard of: a snapshot missed at our start, at 50 robots,
        and a stale leave made us take a box another robot was pushing)."""
        k = self.core
        if k.b.live_coalition(c.task) is not None:
            return
        ts = k.b.tasks[c.task]
        others = set(ts.world_robots) - c.left - set(c.members)
        if others & k.b.alive:
            return
        self.unstart(ts)

    def unstart(self, ts: TaskState) -> None:
        """A task the world saw started that nobody works or holds now: free to plan again."""
        ts.started_at, ts.world_robots = -1.0, ()
        self.core.b.version += 1

    def disband(self, c: Coalition, reason: str, announce: bool, detail: str = "") -> None:
        k = self.core
        if announce:
            k.emit(Leave(task=c.task, auction_id=c.auction_id, reason=reason, detail=detail))
        if k.me in c.members:
            k.crew.drop(c)
        c.move("disbanded", k.now)
        k.b.version += 1
        if reason in ("disband", "timeout"):
            self.release_if_abandoned(c)
        k.cls.touch(c.task)

    def yield_to_working(self, task: str, working: set[str]) -> None:
        """The world counts live robots on `task` that are in none of our coalitions for it:
        views diverged (a link lost for a while, a death that was not one). Theirs is the one
        working, so ours withdraws rather than fight over the object they hold."""
        k = self.core
        if not working:
            return
        for c in k.b.coalitions_for(task):
            if not working & c.members.keys():
                self.disband(c, reason="withdrawn", announce=k.me in c.members)
        if task in self.shadowed and k.b.live_coalition(task) is None:
            self.restore_shadowed(task)

    # ------------------------------------------------------------------ leading
    def lead(self) -> None:
        """As leader: recruit for a short coalition, disband it after the bounded wait, and
        redistribute a task over its time limit (HETERO §4.1)."""
        k = self.core
        now = k.now
        for c in list(k.my_coalitions()):
            if c.leader != k.me:
                continue
            task = k.b.tasks[c.task].task
            if c.state == "short":
                if now - c.short_since >= k.config.recruit_timeout:
                    self.disband(c, reason="disband", announce=True)
                elif k.auctioneer.round is None and k.auctioneer.may_retry(c.task):
                    k.auctioneer.open(c.task, recruit_for=c)
            elif (c.state == "executing" and task.time_limit is not None
                  and c.started_at >= 0 and now - c.started_at > task.time_limit):
                k.b.penalize(c.task, c.members)
                self.disband(c, reason="timeout", announce=True)
            elif c.state == "assembling":
                late = [r for r in sorted(c.members, key=robot_sort_key)  # (its own lateness
                        if r != k.me and r not in c.ready  # is its watchdog's business)
                        and now >= self.ready_due(c, r)]
                if late:  # the others wait for them in vain: the team allocates it afresh
                    self.disband(c, reason="disband", announce=True, detail=(
                        f"{', '.join(late)} not ready {now - c.since:.0f} s after the award"))

    def ready_due(self, c: Coalition, robot: str) -> float:
        """When a member should be ready at the latest: the time it bid to get there (the
        wait for its current task, the drive, the work) with the watchdog's allowance."""
        return c.since + self.core.config.stall_after + TRAVEL_ALLOWANCE * c.costs.get(robot,
                                                                                        0.0)

    def wake_times(self) -> list[float]:
        k = self.core
        times: list[float] = []
        for c in k.my_coalitions():
            if c.leader == k.me and c.state == "short":
                times.append(c.short_since + k.config.recruit_timeout)
            if c.leader == k.me and c.state == "assembling":
                times += [self.ready_due(c, r) for r in c.members
                          if r != k.me and r not in c.ready]
            w = k.b.tasks[c.task].task.window
            if c.state != "executing" and w is not None and w[0] > k.now:
                times.append(w[0])  # (the synchronised start waits for it)
            tl = k.b.tasks[c.task].task.time_limit
            if c.leader == k.me and c.state == "executing" and tl is not None:
                times.append(c.started_at + tl + 1e-3)
        return times

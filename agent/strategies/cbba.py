"""CBBA: the consensus-based bundle algorithm (issue 14; Choi, Brunet and How, "Consensus-Based
Decentralized Auctions for Robust Task Allocation", IEEE T-RO 25(4), 2009). The survey (file
001, §1, its ref. [22]) names it among the coalition-formation algorithms: "CBBA involves
robots engaging in communication and negotiations through a consensus-based framework,
facilitating deliberation on coalition assignments and task allocation". The method below is
the paper's (§IV); its consensus rule table is in agent.strategies.cbba_consensus.

Phase 1, bundle construction (§IV-A, Algorithm 3): robot i adds to its bundle b_i the item J
of best marginal score c_iJ = max_n S(p_i (+)_n {J}) - S(p_i) among the items it would win
(h_ij = I(c_ij > y_ij)), inserted at the best place n_J of its path p_i, with y_iJ = c_iJ and
z_iJ = i, until |b_i| = L_t (`bundle_size`). The score is the paper's time-discounted reward
(§VI: "c_j(tau) = lambda^tau_j R_j", R_j = 1 here): S(p) = sum over p of lambda^tau_j, tau_j
the Table I completion time of j along p (agent.costs: from where and when the robot is free,
drive to the task, its execution; a task's window start waits), which has the diminishing
marginal gain CBBA needs (§IV-A: adding items only delays the others). A task the robot was
penalised for (time limit, stall) is scored FAILURE_PENALTY s later: others first.

Phase 2, consensus (§IV-B): each robot sends its y_i, z_i, s_i as one `bundle` message
(View.send; tuples: the items with a winner, their y and z, then s) whenever y_i or z_i
changed, once per decision; every robot hears every robot (neighbours = all robots alive, a
network of diameter 1). On a message it applies Table I, then releases its
bundle from its first outbid item on (eq. (7)), then builds again: the two phases alternate
until nothing changes, which CBBA proves conflict-free (§V).

What muster adds, and how its missions are expressed:
- Multi-robot tasks: a role of count n is n items (task, role, slot), each won separately; a
  robot holds at most one item of a task. A task is won when every item has a winner; the
  core's auction then forms the coalition: the lowest-numbered winner leads it (`select`), and
  only the winners bid, their Table I cost (the core reads costs as seconds). A robot's tau
  for a task is its own arrival, not the coalition's (the paper's tasks are single-agent).
- Precedence: only tasks whose predecessors are achieved are biddable (the paper has none);
  items of achieved tasks and of robots lost are reset by every robot alike.
- Dynamics: bundles are rebuilt at every decision (a free robot's `select`, a busy one's
  `acquiesce`) and every message; bids stand until outbid or the task is achieved.
Not expressed: the world's hint that a blocked push needs more robots (TaskState.reqno_hint;
the item set is fixed by the mission), and resending after a lost message.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from missions.roles import first_role
from missions.timing import execution_time

from ..beliefs import OpenAuction
from ..coalition import robot_sort_key
from ..costs import FAILURE_PENALTY, task_cost, travel_time
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec
from .acquiescence import as_now
from .cbba_consensus import NONE, consensus, outbids, release

Item = tuple[str, int, int]  # (task id, role index, slot within the role's count)


@dataclass(frozen=True)
class CbbaOptions:
    bundle_size: int = 4  # L_t: the most items a robot's bundle holds (Algorithm 3)
    discount: float = 0.99  # lambda per sim second of the time-discounted reward (§VI)


class Cbba(Strategy):
    name = "cbba"
    has_messages = True

    def __init__(self, view, options: CbbaOptions | None = None):
        super().__init__(view, options or CbbaOptions())
        m = view.mission
        self.items: list[Item] = [(t.id, r, k) for t in m.tasks for r, role in
                                  enumerate(t.roles) for k in range(role.count)]
        self.of_task: dict[str, list[int]] = {}
        for j, (tid, _, _) in enumerate(self.items):
            self.of_task.setdefault(tid, []).append(j)
        self.robots = sorted((r.id for r in m.robots), key=robot_sort_key)
        self.index = {r: n for n, r in enumerate(self.robots)}
        self.i = self.index[view.me]
        self.y = [0.0] * len(self.items)  # winning bids
        self.z = [NONE] * len(self.items)  # winners (robot indices)
        self.s = [0.0] * len(self.robots)  # time stamps of the latest information per robot
        self.bundle: list[int] = []  # b_i, in the order items were added
        self.path: list[int] = []  # p_i, in the order they are to be done
        self.sent: tuple | None = None
        self.seen = (-1, -1)  # the beliefs' versions the bundle was last built for
        self.dirty = True
        self.dropped: set[str] = set()  # tasks given up after a penalty (not dropped twice)

    # ------------------------------------------------------------------ phase 2
    def on_message(self, sender: str, kind: str, task: str, data: Any, now: float) -> None:
        k = self.index.get(sender)
        got = self._unpack(data) if kind == "bundle" and k is not None and k != self.i \
            else None
        if got is None:
            return  # (a peer's bug: dropped, as the core drops bad bytes)
        if consensus(self.i, k, now, *got, self.y, self.z, self.s):
            self.dirty = True
        # (phase 1 and the answer wait for the decision that follows: the core decides once
        # per batch of messages, so a robot answers a burst of bundles with one of its own)

    def _pack(self) -> tuple:
        """(items won, their bids, their winners, s): y_ij = 0 and z_ij = NONE elsewhere."""
        won = [j for j, z in enumerate(self.z) if z != NONE]
        return (tuple(won), tuple(self.y[j] for j in won), tuple(self.z[j] for j in won),
                tuple(self.s))

    def _unpack(self, data: Any) -> tuple[list[float], list[int], list[float]] | None:
        """The sender's full y, z, s from its message; None when it does not fit."""
        try:
            won, ys, zs, s_k = data
            y_k, z_k = [0.0] * len(self.y), [NONE] * len(self.z)
            if len(ys) != len(won) or len(zs) != len(won) or len(s_k) != len(self.s):
                return None
            for j, y, z in zip(won, ys, zs):
                if not (0 <= j < len(y_k) and 0 <= z < len(self.robots) and y > 0.0):
                    return None
                y_k[j], z_k[j] = float(y), int(z)
            return y_k, z_k, [float(v) for v in s_k]
        except (TypeError, ValueError):
            return None

    def _refresh(self, now: float) -> None:
        """Forget what no longer holds, release the bundle's outbid tail, build it again,
        and tell the others when y or z changed."""
        b = self.view.beliefs
        key = (b.version, b.alive_version)
        if not self.dirty and key == self.seen:
            return
        self.seen, self.dirty = key, False
        self._forget()
        release(self.i, self.bundle, self.y, self.z)
        self.path = [j for j in self.path if j in self.bundle]
        self._build(now)
        msg = (tuple(self.y), tuple(self.z))
        if msg != self.sent:
            self.sent = msg
            self.s[self.i] = now
            self.view.send("bundle", self._pack())

    def _forget(self) -> None:
        """Items of achieved tasks and of robots lost are nobody's (every robot resets them
        alike); a task this robot was penalised for leaves its bundle once."""
        b = self.view.beliefs
        alive = {self.index[r] for r in b.alive if r in self.index}
        for j, (tid, _, _) in enumerate(self.items):
            gone = b.tasks[tid].achieved or tid in b.closed \
                or (self.z[j] != NONE and self.z[j] not in alive)
            if gone and self.z[j] != NONE:
                self.y[j], self.z[j] = 0.0, NONE
            if self.view.me in b.tasks[tid].penalized and tid not in self.dropped \
                    and self.z[j] == self.i:
                self.y[j], self.z[j] = 0.0, NONE
        self.dropped |= {t for t, s in b.tasks.items() if self.view.me in s.penalized}
        achieved = [j for j in self.bundle if b.tasks[self.items[j][0]].achieved
                    or self.items[j][0] in b.closed]  # (closed: an optional task that no
        for j in achieved:  # longer can happen) done, not outbid: the rest of the bundle stands
            self.bundle.remove(j)

    # ------------------------------------------------------------------ phase 1
    def _build(self, now: float) -> None:
        """Algorithm 3: add the item of best marginal score the robot would win, at its best
        place in the path, until the bundle is full or no item is worth it."""
        while len(self.bundle) < self.options.bundle_size:
            base = self._score(self.path, now)
            best: tuple[float, int, int] | None = None  # (gain, -item, place)
            for j in self._biddable(now):
                gain, place = self._marginal(j, base, now)
                if gain > 0.0 and outbids(gain, self.i, self.y[j], self.z[j]) and (
                        best is None or (gain, -j) > best[:2]):
                    best = (gain, -j, place)
            if best is None:
                return
            gain, j, place = best[0], -best[1], best[2]
            self.bundle.append(j)
            self.path.insert(place, j)
            self.y[j], self.z[j] = gain, self.i

    def _biddable(self, now: float) -> list[int]:
        """Items of open tasks whose role this robot fills, no other item of which it holds,
        that no coalition without it has taken."""
        v, b = self.view, self.view.beliefs
        held = {self.items[j][0] for j in self.bundle}
        out = []
        for tid, js in self.of_task.items():
            ts = b.tasks[tid]
            if tid in held or ts.achieved or tid in b.closed or not b.deps_done(ts.task) \
                    or tid not in v.classifier.suitable or not v.classifier.executable(tid):
                continue
            if ts.task.window is not None and now > ts.task.window[1]:
                continue
            c = b.live_coalition(tid)
            if c is not None and v.me not in c.members:
                continue
            caps = ts.task.roles
            out += [j for j in js if v.mission.robot_type(v.me).has_all(
                caps[self.items[j][1]].caps) and self.z[j] != self.i]
        return out

    def _marginal(self, j: int, base: float, now: float) -> tuple[float, int]:
        """c_ij = max over places n of S(p (+)_n j) - S(p), and the best n (the first)."""
        best = (-1.0, 0)
        for n in range(len(self.path) + 1):
            gain = self._score(self.path[:n] + [j] + self.path[n:], now) - base
            if gain > best[0]:
                best = (gain, n)
        return best

    def _score(self, path: list[int], now: float) -> float:
        """S(p) = sum of lambda^tau_j, tau_j the Table I completion time of j along p."""
        v, b = self.view, self.view.beliefs
        rt = v.mission.robot_type(v.me)
        t, pos = v.my_free_at(now)
        total = 0.0
        for j in path:
            tid = self.items[j][0]
            task = as_now(b, b.tasks[tid].task)
            t += travel_time(v.mission, rt, pos, v.mission.task_start(task))
            if task.window is not None:
                t = max(t, task.window[0])
            t += execution_time(v.mission, task, rt.speed)
            pos = v.mission.task_end(task)
            late = FAILURE_PENALTY if v.me in b.tasks[tid].penalized else 0.0
            total += self.options.discount ** (t + late)
        return total

    # ------------------------------------------------------------------ the core's questions
    def winners(self, tid: str) -> list[str] | None:
        """The robots that won the task's items, or None while some item has no winner."""
        zs = [self.z[j] for j in self.of_task[tid]]
        return None if NONE in zs else [self.robots[n] for n in zs]

    def select(self, now: float) -> Selection | None:
        self._refresh(now)
        v, b = self.view, self.view.beliefs
        free = set(b.free_robots())
        for j in self.path:
            tid = self.items[j][0]
            ts, won = b.tasks[tid], self.winners(tid)
            if won is None or not all(r in free for r in won) or ts.achieved \
                    or b.in_execution(tid) or not b.deps_done(ts.task) \
                    or not v.classifier.executable(tid):
                continue
            if ts.task.window is None or ts.task.window[0] <= now:
                return Selection(tid, lead=min(won, key=robot_sort_key) == v.me)
        return None

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v, b = self.view, self.view.beliefs
        if auction.task not in v.classifier.suitable:
            return BidDecision(reason="unsuitable")
        if v.me in b.busy_robots():
            return BidDecision(reason="busy")
        mine = [self.items[j][1] for j in self.of_task[auction.task] if self.z[j] == self.i]
        if not mine:
            return BidDecision(reason="committed")  # the consensus gave it to others
        task = b.tasks[auction.task].task
        want = tuple(task.roles[mine[0]].caps)
        role = next((n for n, r in enumerate(auction.roles) if tuple(r.caps) == want),
                    first_role(v.mission, v.me, auction.roles))
        if role < 0:
            return BidDecision(reason="unsuitable")
        cost = task_cost(v.mission, v.mission.robot_type(v.me), v.body.pos, now, now,
                         as_now(b, task))
        return BidDecision(role, cost + (FAILURE_PENALTY if v.me in
                                         b.tasks[auction.task].penalized else 0.0))

    def expected_bidders(self, task: str, roles: tuple, now: float) -> set[str]:
        """The free robots alive that won one of the task's items (only they bid)."""
        b = self.view.beliefs
        busy = b.busy_robots()
        won = {self.robots[self.z[j]] for j in self.of_task.get(task, ()) if self.z[j] != NONE}
        return {r for r in won if r in b.alive and r not in busy and r != self.view.me}

    def acquiesce(self, now: float) -> list[tuple[str, str]]:
        self._refresh(now)  # (a busy robot bids ahead for what it does next)
        return []

    def wakeups(self, now: float) -> list[float]:
        """The window starts of tasks on this robot's path (nothing else is timed)."""
        b = self.view.beliefs
        times = [b.tasks[self.items[j][0]].task.window[0] for j in self.path
                 if b.tasks[self.items[j][0]].task.window is not None]
        future = [t for t in times if t > now]
        return [min(future)] if future else []


SPEC = StrategySpec(
    name="cbba",
    summary="CBBA (Choi, Brunet, How): bundles of best marginal time-discounted score, "
            "made conflict-free by a consensus on winning bids",
    make=lambda view, options: Cbba(view, options), options=CbbaOptions)

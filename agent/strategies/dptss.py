"""DPTSS: the Dynamic Priority-based Task Selection Scheme (DPTSS §IV-B, Algorithms 1–3).

On every relevant change the robot classifies the tasks (agent.classify), builds its critical
list (P = required / suitable alive > 0.5), builds its rough schedule from a look-ahead of the
whole mission (agent.lookahead: the estimated start and completion times Algorithm 1 orders by),
checks its consumable capacity against its critical tasks (Algorithm 2) and selects (Algorithm 3):
continue its current task, open an auction for the top active task of its schedule (or join the
one its designated lead opens), join a coalition being formed, or stay idle.

Consistent tie-breaking keeps robots with the same beliefs in agreement: the look-ahead is a
deterministic function of shared beliefs, robots are matched to the tasks due now in schedule
order by robot id, and the lowest-id member of a task's coalition-to-be leads its auction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from missions.roles import assign_roles, first_role

from ..beliefs import OpenAuction
from ..classify import critical_list
from ..coalition import robot_sort_key
from ..costs import FAILURE_PENALTY, SWITCH_PENALTY, energy_cost, task_cost
from ..lookahead import Plan, fixed_tasks, make_plan
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec

DUE_EPS = 1e-6
# Matchings by everything they read (`Dptss._match_inputs`), shared by the cores of one process:
# in `muster sim` robots with the same beliefs match once between them.
_assign_memo: dict[tuple, "Assignment"] = {}
ASSIGN_MEMO_SIZE = 4096
_NOW = object()  # a deviation "now": whenever it is noticed


@dataclass(frozen=True)
class Assignment:
    """Who does what right now, derived from the plan: task -> ((robot, role), ...), and the
    member that leads each task's auction (the lowest id among the free members)."""

    tasks: dict[str, tuple[tuple[str, int], ...]]
    leads: dict[str, str]

    def task_of(self, robot: str) -> tuple[str, int] | None:
        for tid, members in self.tasks.items():
            for r, role in members:
                if r == robot:
                    return tid, role
        return None

    def lead_of(self, task: str) -> str:
        return self.leads[task]


@dataclass(frozen=True)
class DptssOptions:
    """DPTSS's knobs (`--strategy-opt KEY=VALUE`)."""

    initial_passes: int = 400  # look-ahead improvement passes for the first plan
    repair_passes: int = 8  # ... and for a re-plan after reality departed from the plan
    # The same where plans include travel (list-schedule passes, each over the whole mission).
    # Fewer would be cheaper, but 4/2 lengthened `muster sim` makespans by 4.7 % on average at
    # 100 robots (6 seeds; 4 of them longer) while 10-50 robots showed only noise.
    travel_initial_passes: int = 400  # (the look-ahead takes at most 12; the number seeds it)
    travel_repair_passes: int = 8
    plan_tolerance: float = 0.25  # s: deviation from the plan that triggers a re-plan
    travel_tolerance: float = 2.0  # s: the same where plans include travel estimates
    stall_grace: float = 1.5  # s: an active task untouched this long is led by whoever is best


class Dptss(Strategy):
    name = "dptss"
    plans_ahead = True

    def __init__(self, view, options: DptssOptions | None = None):
        super().__init__(view, options or DptssOptions())
        self.plan: Plan | None = None
        self.plan_fixed: dict[str, float] = {}
        self.replans = 0
        self._assign_key: tuple | None = None
        self._holds_key: tuple | None = None
        # Active tasks nobody took -> when they should have been started: when first seen idle,
        # or the plan's start then if later (the look-ahead may hold a task back on purpose,
        # once). Re-plans that keep postponing it do not hold it again, or robots whose plans
        # each give it to another would wait for each other forever.
        self._due_at: dict[str, float] = {}
        self._assign: Assignment | None = None
        self._plan_penalties = 0  # beliefs.penalties when the plan was made
        self._plan_serial = 0  # bumped with every plan taken (the deviation watch follows it)
        self._watch_key: tuple | None = None
        self._watch: tuple[float, list[float], object] = (math.inf, [], None)

    # ------------------------------------------------------------------ the rough schedule
    def current_plan(self, now: float) -> Plan:
        """The look-ahead, recomputed only when reality departed from it (or on first use).

        A re-plan starts from a time every robot agrees on: the moment the deviation became
        certain (a world time stamp, or a planned time plus the tolerance), never later than the
        newest world stamp seen; so robots with the same world facts make the same plan.
        """
        b = self.view.beliefs
        key = (round(now, 9), b.version, len(b.alive))
        if self.plan is not None and key == self._holds_key:
            return self.plan
        dev = None if self.plan is None else self._deviation(now)
        if self.plan is None or dev is not None:
            first = self.plan is None
            cfg = self.options
            if b.mission.zero_travel:
                passes = cfg.initial_passes if first else cfg.repair_passes
            else:
                passes = cfg.travel_initial_passes if first else cfg.travel_repair_passes
            t0 = max(b.world_time, dev if dev is not None else now)
            t0 = min(t0, now)
            self.plan = make_plan(b, self.view.classifier, t0, passes)
            self._plan_penalties = b.penalties
            self.plan_fixed = {f.task: f.end for f in fixed_tasks(b, t0)}
            self._plan_serial += 1
            self.replans += 0 if first else 1
        self._holds_key = key
        return self.plan

    def _deviation(self, now: float) -> float | None:
        """When reality departed from the plan by more than the tolerance, or None.

        The checks run in a fixed order and the first that fails answers. Those that read only
        beliefs are worked out once per plan and state of those beliefs (`_deviation_watch`); those
        that read the clock ("not started by its planned start plus the tolerance") are kept as
        thresholds, so a robot hearing call after call at new instants, with nothing else
        changed, answers from them without going over the mission again."""
        b = self.view.beliefs
        # (what the watch reads: the plan, the tasks' starts and achievements, the robots alive,
        # the penalties, the optional tasks closed; not the coalitions, whose messages bump
        # `version` far more often)
        key = (self._plan_serial, b.facts_version, b.alive_version, len(b.alive), b.penalties,
               len(b.closed))  # (an optional task closes by the clock, too: a window passed)
        if self._watch_key != key:
            self._watch, self._watch_key = self._deviation_watch(), key
        first_due, timed, fact = self._watch
        if now > first_due:  # some clock check fails: the first of them in order answers
            return next(t for t in timed if now > t)
        return now if fact is _NOW else fact

    def _deviation_watch(self) -> tuple[float, list[float], object]:
        """The checks of `_deviation` in order, up to the first that fails on beliefs alone:
        (earliest clock threshold, the clock thresholds (each, once passed, is the deviation's
        time), that first failure: a time, _NOW for "now", or None)."""
        b, p = self.view.beliefs, self.plan
        assert p is not None
        # With travel, the plan's times are estimates of driving too: allow them more slack.
        tol = self.options.plan_tolerance if p.mode == "pool" else \
            self.options.travel_tolerance
        # With travel, a start earlier than planned is no news: its robots were planned for it,
        # and its early end is (the achievement check). Re-planning on it was two re-plans in
        # three on generated missions, and made no plan better.
        early_ok = p.mode == "robots"
        timed: list[float] = []

        def watch(fact: object) -> tuple[float, list[float], object]:
            return min(timed, default=math.inf), timed, fact

        if p.alive != frozenset(b.alive) or self._plan_penalties != b.penalties:
            return watch(_NOW)  # (a robot failed a task: the plan may count on it for that task)
        for tid, end in self.plan_fixed.items():
            ts = b.tasks[tid]
            if ts.achieved:
                if abs(ts.achieved_at - end) > tol:
                    return watch(ts.achieved_at)
            elif ts.started_at < 0:  # its coalition gave it up
                return watch(_NOW)
            else:
                timed.append(end + tol)
        for tid, pt in p.tasks.items():
            ts = b.tasks[tid]
            if tid in b.closed and ts.started_at < 0:
                return watch(_NOW)  # an optional task that can no longer happen (its game began)
            if ts.achieved:
                if abs(ts.achieved_at - pt.finish) > tol:
                    return watch(ts.achieved_at)
            elif ts.started_at >= 0:
                if ts.started_at - pt.start > tol or (pt.start - ts.started_at > tol
                                                      and not early_ok):
                    return watch(ts.started_at)
                timed.append(pt.finish + tol)
            else:
                timed.append(pt.start + tol)
        for tid, ts in b.tasks.items():  # a start the plan did not foresee
            if ts.started_at >= 0 and not ts.achieved and tid not in p.tasks \
                    and tid not in self.plan_fixed:
                return watch(ts.started_at)
        return watch(None)

    def rough_schedule(self, now: float) -> list[str]:
        """Algorithm 1: this robot's eligible tasks in the look-ahead's topological order
        (ascending estimated start, then completion); active tasks keyed by that order and cost."""
        plan = self.current_plan(now)
        eligible = set(self.view.classifier.eligible())
        return [t for t in plan.order if t in eligible]

    def assignment(self, now: float) -> Assignment:
        """The tasks due now matched to the free robots, in schedule order (deterministic)."""
        plan = self.current_plan(now)
        b = self.view.beliefs
        # Only pool plans match by the clock (the tasks due by now); a robots-mode matching is
        # the same at every instant until the plan or the beliefs change, and busy robots ask
        # for it with every call for bids they hear.
        when = round(now, 9) if plan.mode == "pool" else None
        key = (self._plan_serial, when, b.version, b.alive_version)
        if key != self._assign_key or self._assign is None:
            free = b.free_robots()
            shared = self._match_inputs(plan, when, free)
            hit = _assign_memo.get(shared)
            if hit is None:
                hit = _assign_memo[shared] = self._match(plan, now, free)
                if len(_assign_memo) > ASSIGN_MEMO_SIZE:
                    _assign_memo.pop(next(iter(_assign_memo)))
            self._assign_key, self._assign = key, hit
        return self._assign

    def _match_inputs(self, plan: Plan, when: float | None, free: tuple[str, ...]) -> tuple:
        """Everything `_match` reads, for the memo the cores of one process share: the plan,
        the clock (pool mode), the free robots, those that could take a next task, the short
        coalitions with their members' roles, and which planned tasks are open to allocate."""
        b = self.view.beliefs
        short = tuple((c.task, c.auction_id, tuple(sorted(c.members.items())))
                      for c in sorted((c for c in b.coalitions.values() if c.state == "short"),
                                      key=lambda c: c.task))
        tasks, live, undone = b.tasks, b.live_tasks(), b.undone_deps()
        # (`b.live_coalition(t) is None` and `b.deps_done`, spelled out: this goes over the
        # whole plan for every belief version of every robot)
        open_ = tuple(t for t in plan.order if not tasks[t].achieved
                      and ((c := live.get(t)) is None or not c.live) and undone[t] == 0)
        nextable = () if plan.mode == "pool" else tuple(_busy_with_one(b))
        return (plan.serial, when, free, nextable, short, open_)

    def _match(self, plan: Plan, now: float, free: tuple[str, ...]) -> Assignment:
        b, m = self.view.beliefs, self.view.mission
        pool = list(free)
        # With travel, a robot busy with one task can be the planned member of its next one:
        # it bids from its current task's end point and starts after it (docs/architecture.md §5).
        nextable = [] if plan.mode == "pool" else _busy_with_one(b)
        out: dict[str, tuple[tuple[str, int], ...]] = {}
        leads: dict[str, str] = {}
        for tid, roles in _short_coalition_needs(b, m, pool):  # repairs come first
            out[tid] = tuple(roles)
            leads[tid] = min((r for r, _ in roles), key=robot_sort_key)
        for tid in plan.order:
            pt = plan.tasks[tid]
            ts = b.tasks[tid]
            if pt.start > now + DUE_EPS and plan.mode == "pool":
                break
            if ts.achieved or b.live_coalition(tid) is not None or not b.deps_done(ts.task):
                continue
            if plan.mode == "robots":
                members = [r for r in pt.members if r in pool or r in nextable]
                free_members = [r for r in members if r in pool]
                if len(members) != len(pt.members) or not free_members:
                    continue
                roles = assign_roles(m, ts.task, members)
                if roles is None:
                    continue
                lead = min(free_members, key=robot_sort_key)
            else:
                roles = _fill(m, ts.task, pool, dict(pt.pools))
                if roles is None:
                    continue
                lead = min((r for r, _ in roles), key=robot_sort_key)
            out[tid] = tuple(roles)
            leads[tid] = lead
            for r, _ in roles:
                if r in pool:
                    pool.remove(r)
                else:
                    nextable.remove(r)
        return Assignment(out, leads)

    # ------------------------------------------------------------------ Algorithm 2 and 3
    def select(self, now: float) -> Selection | None:
        v = self.view
        mine = self.assignment(now).task_of(v.me)
        if mine is None:
            return self._unstick(now)
        tid, _ = mine
        if not self._capacity_allows(tid, critical_list(v.beliefs, v.classifier)):
            return None
        return Selection(tid, lead=self.assignment(now).lead_of(tid) == v.me)

    def _unstick(self, now: float) -> Selection | None:
        """Liveness when plans disagree (robots that heard the world at different moments can
        each assign a task to another): an active task nobody has touched for `stall_grace`
        seconds is led by the free suitable robot that can start it soonest, in this robot's
        view (ties to the lower id), as a rough schedule without look-ahead would do."""
        v, b = self.view, self.view.beliefs
        active = [t for t in v.classifier.of("active")]
        due = self._due_at
        for t in list(due):
            if t not in active:
                del due[t]
        plan = self.current_plan(now)
        for t in active:
            if t not in due:
                due[t] = max(now, plan.tasks[t].start) if t in plan.tasks else now
        stuck = [t for t in active if now - due[t] >= self.options.stall_grace]
        if not stuck:
            return None
        tid = min(stuck, key=lambda t: (plan.rank(t), t))
        task = b.tasks[tid].task
        free = b.free_robots()
        m = v.mission

        failed = b.tasks[tid].penalized

        def soonest(r: str) -> tuple[float, str]:
            # Every robot ranks every one, itself included, from the places they all share
            # (PeerView.anchor): one ranking its own exact place and the others' last statuses,
            # 14 idle robots each found itself soonest and led a task given up (30 robots).
            pos = b.peers[r].anchor
            rt = m.robot_type(r)
            cost = task_cost(m, rt, pos, now, now, task) + (FAILURE_PENALTY if r in failed
                                                              else 0.0)
            return (round(cost, 6), robot_sort_key(r))

        able = [r for r in free if any(m.robot_type(r).has_all(ro.caps) for ro in task.roles)]
        if v.me in failed and any(r not in failed and r in b.alive
                                  and any(m.robot_type(r).has_all(ro.caps) for ro in task.roles)
                                  for r in b.peers):
            return None  # it failed this task: another able robot takes it when it is free
        if v.me not in able:
            return None
        return Selection(tid, lead=min(able, key=soonest) == v.me)

    def _capacity_allows(self, tid: str, critical: list[tuple[str, float]]) -> bool:
        """Algorithm 2: keep the battery needed by this robot's critical tasks in reserve."""
        v = self.view
        rt = v.mission.robot_type(v.me)
        crit = [t for t, _ in critical]
        reserve = v.body.battery
        for t in crit:
            reserve -= energy_cost(v.mission, rt, v.body.pos, v.beliefs.tasks[t].task)
            if reserve < 0:  # not achievable anyway: do not hold anything back
                reserve = v.body.battery
                break
        if tid in crit:
            return True
        return reserve - energy_cost(v.mission, rt, v.body.pos, v.beliefs.tasks[tid].task) > 0

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v = self.view
        b = v.beliefs
        task = b.tasks[auction.task].task
        if auction.task not in v.classifier.suitable:
            return BidDecision(reason="unsuitable")
        rt = v.mission.robot_type(v.me)
        free_at, pos = v.my_free_at(now)
        cost = task_cost(v.mission, rt, pos, free_at, now, task)
        if v.me in b.tasks[auction.task].penalized:
            cost += FAILURE_PENALTY  # it failed this task: any other robot comes first
        if v.me in b.busy_robots():
            return self._bid_while_busy(auction, task, cost, now)
        if b.live_coalition(auction.task) is not None:  # recruiting for a coalition in need
            need = self.assignment(now).task_of(v.me)
            if need is None or need[0] == auction.task:
                role = first_role(v.mission, v.me, auction.roles)
                if role >= 0:
                    return BidDecision(role, cost)
            return BidDecision(reason="committed")
        mine = self.assignment(now).task_of(v.me)
        if mine is not None and mine[0] == auction.task:
            return BidDecision(_role_index(task, auction.roles, mine[1]), cost)
        if mine is None:
            role = first_role(v.mission, v.me, auction.roles)
            if role >= 0:  # not needed elsewhere now: help, but let planned robots come first
                return BidDecision(role, cost + SWITCH_PENALTY)
        return BidDecision(reason="committed")

    def _bid_while_busy(self, auction: OpenAuction, task, cost: float,
                        now: float) -> BidDecision:
        """A committed robot bids only (a) for its planned next task, from its current task's
        end point, or (b) when its coalition fell short and cannot start: it may then yield to
        a clearly better task (its cost plus the switching penalty)."""
        v, b = self.view, self.view.beliefs
        mine = [c for c in b.commitments(v.me)]
        role = first_role(v.mission, v.me, auction.roles)
        if role < 0 or any(c.task == auction.task for c in mine):
            return BidDecision(reason="busy")  # (a member never bids to recruit itself)
        # (Asked even when the answer cannot be used: the matching may re-plan now, and a robot
        # that skipped it re-planned later, from other facts; 5.9 % longer at 100 robots.)
        nxt = self.assignment(now).task_of(v.me)
        if nxt is not None and nxt[0] == auction.task and len(mine) == 1 \
                and mine[0].state == "executing":  # (the core queues it only then)
            return BidDecision(_role_index(task, auction.roles, nxt[1]), cost)
        stuck = all(c.state == "short" and b.tasks[c.task].started_at < 0 for c in mine)
        if mine and stuck:
            return BidDecision(role, cost + SWITCH_PENALTY)
        return BidDecision(reason="busy")

    def expected_bidders(self, task: str, roles: tuple, now: float) -> set[str]:
        """The free suitable robots, plus the busy ones the plan counts on for this task."""
        out = super().expected_bidders(task, roles, now)
        plan = self.plan
        if plan is not None and plan.mode == "robots" and task in plan.tasks:
            alive = self.view.beliefs.alive
            out |= {r for r in plan.tasks[task].members if r in alive and r != self.view.me}
        return out

    def wakeups(self, now: float) -> list[float]:
        plan = self.plan
        if plan is None:
            return []
        cfg = self.options
        out = [t + cfg.stall_grace for t in self._due_at.values() if t + cfg.stall_grace > now]
        start = plan.next_start(now + DUE_EPS)
        if start is not None:
            out.append(start)
        finish = plan.next_finish(now)
        if finish is not None:
            out.append(finish + cfg.plan_tolerance * 1.01)
        out += [e + cfg.plan_tolerance * 1.01 for e in self.plan_fixed.values() if e > now]
        return [min(out)] if out else []


def _busy_with_one(b) -> list[str]:
    """Robots in exactly one live coalition (they could take a next task after it)."""
    out = []
    b.index_commitments()  # one index for all of them, rather than a scan per robot
    for r in sorted(b.busy_robots(), key=robot_sort_key):
        if len(b.commitments(r)) == 1:
            out.append(r)
    return out


def _short_coalition_needs(b, m, pool: list[str]) -> list[tuple[str, list[tuple[str, int]]]]:
    """Free robots matched to the missing roles of coalitions that fell short (removed from
    `pool`)."""
    out = []
    for c in sorted((c for c in b.coalitions.values() if c.state == "short"),
                    key=lambda c: c.task):
        task = b.tasks[c.task].task
        missing = c.missing([r.count for r in task.roles])
        chosen: list[tuple[str, int]] = []
        for i, n in enumerate(missing):
            cands = [r for r in pool if m.robot_type(r).has_all(task.roles[i].caps)][:n]
            for r in cands:
                pool.remove(r)
                chosen.append((r, i))
        if chosen:
            out.append((c.task, chosen))
    return out


def _fill(m, task, pool: list[str], pools: dict[str, int]) -> list[tuple[str, int]] | None:
    """Pick free robots for every role, preferring the robot types the plan counted on."""
    chosen: list[tuple[str, int]] = []
    used: set[str] = set()
    left = dict(pools)
    for i, role in enumerate(task.roles):
        cands = [r for r in pool if r not in used and m.robot_type(r).has_all(role.caps)]
        cands.sort(key=lambda r: (left.get(m.robot_by_id[r].type, 0) <= 0, robot_sort_key(r)))
        if len(cands) < role.count:
            return None
        for r in cands[:role.count]:
            used.add(r)
            t = m.robot_by_id[r].type
            left[t] = left.get(t, 0) - 1
            chosen.append((r, i))
    return chosen


def _role_index(task, roles, task_role: int) -> int:
    """Map a role index of the task onto the auction's role list (identical unless recruiting)."""
    want = task.roles[task_role].caps
    for i, role in enumerate(roles):
        if tuple(role.caps) == tuple(want):
            return i
    return 0


def _make(view, options: DptssOptions) -> Dptss:
    return Dptss(view, options)


SPEC = StrategySpec(
    name="dptss",
    summary="DEMIR-CF's Dynamic Priority-based Task Selection Scheme (look-ahead schedule, "
            "critical list, contract-net coalitions)",
    make=_make, options=DptssOptions)

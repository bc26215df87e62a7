"""PSO: particle swarm optimisation of robot positions toward subtasks (the survey, file 001,
§3 and §3.3; issue 14).

What the survey says, and what muster takes from it:

    §3 "each robot selects the nearest subtask to ensure efficient CF"; eq. (4) C_r,s, the
    capability of robot r for subtask s.
    §3.3 "each 'particle' represents a potential solution, in our case, the position of each
    robot in the warehouse ... (8) x_i(0) = (x_i(0), y_i(0)), i = 1..N. The velocities of the
    particles are also initialized randomly ... The score S_i of each particle (robot) is
    defined as: (9) S_i = sum_{s=1..M} c_i,s / d_i,s ... Each robot maintains its personal best
    position P_i ... (10) P_i(t) = argmax S_i(t). There is also a global best position g that
    corresponds to the highest score achieved by any robot across the swarm: (11) g(t) =
    argmax S_i(t). ... v_i(t+1) = w*v_i(t) + c1 r1 (p_i(t) - x_i(t)) + c2 r2 (g(t) - x_i(t))
    [w inertia weight, c1 cognitive weight, c2 social weight, r1, r2 random scalars in
    [0,1]] ... x_i(t+1) = x_i(t) + v_i(t+1). ... Over 20 iterations ... the PSO algorithm
    prioritized the first subtask, allocating all robots towards its completion. ... It
    doesn't form traditional coalitions but directs agents (particles) towards optimal
    solutions."

muster's reading. At a decision, a free robot runs the swarm over the free alive robots F it
believes in (itself included), one particle per robot: x_j(0) its agreed place
(`PeerView.anchor`, which every robot shares: dptss's lesson), v_j(0) drawn per component in
[-arena size, +arena size]. S_j(x) = sum over the open tasks s of c_j,s / max(d(x, s), d_min),
c_j,s the rating its type has for the caps of the first role of s it fills (0 if none; 1 for a
role asking no capability: any robot does it fully; times FAILURE_MERIT if it was penalised for
s: others first, and it still when nobody else can). Positions are
clamped to the arena, velocities to +-arena size (the usual v_max). In a zero-travel mission
every d is d_min. The swarm's random source is `random.Random` seeded from the option `seed`
and the swarm's inputs (never the robot, never the time), so every robot with the same beliefs
computes the same swarm. The survey gives no values for w, c1, c2: the options default to the
common 0.7, 1.5, 1.5; `iterations` defaults to the survey's 20.

The swarm "directs agents towards optimal solutions" and forms no coalition: the choice. Robot
i pursues the open task s it fills that maximises its own term c_i,s / d(p_i, s) at its
personal best p_i (ties: lower task id); of the free robots whose swarm choice is the same
task, the lowest (Table I cost, robot id) leads its auction, the others wait for its call. The
core's contract net then forms the coalition: every free robot able to fill a role bids its
Table I cost (agent.costs.task_cost), the cheapest fill the roles.
"""

from __future__ import annotations

import math
import random
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

from missions.model import Mission, Point, RobotType, Task, distance
from missions.roles import first_role

from ..beliefs import OpenAuction
from ..classify import staffable_tasks
from ..coalition import robot_sort_key
from ..costs import FAILURE_MERIT, FAILURE_PENALTY, task_cost
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec
from .acquiescence import as_now

PLACE_DIGITS = 3  # positions rounded to the mm: the memo key, and what the swarm starts from
# Swarms kept, shared by the cores of one process (`muster sim` runs fifty robots that each
# compute the same swarm): a swarm is a pure function of its input and options
MEMO_SIZE = 256
MEMO: OrderedDict[tuple, "Swarm"] = OrderedDict()


@dataclass(frozen=True)
class PsoOptions:
    """§3.3's parameters (`--strategy-opt KEY=VALUE`); the survey gives no values for w, c1, c2."""

    w: float = 0.7  # inertia weight
    c1: float = 1.5  # cognitive weight: pull toward the particle's personal best
    c2: float = 1.5  # social weight: pull toward the swarm's global best
    iterations: int = 20  # the survey's "20 iterations"
    d_min: float = 0.5  # m: the least distance eq. (9) divides by (a score stays finite)
    seed: int = 0  # the swarm's shared random source (with its inputs)


@dataclass(frozen=True)
class SwarmInput:
    """Everything a swarm depends on: robots with the same beliefs build the same one."""

    robots: tuple[str, ...]  # F, in robot order
    starts: tuple[Point, ...]  # x_j(0), eq. (8)
    tasks: tuple[str, ...]  # the open tasks, sorted
    targets: tuple[Point, ...]  # where each task starts
    c: tuple[tuple[float, ...], ...]  # c[j][s], eq. (4)'s capability (0: cannot or failed)
    size: Point  # the arena's width and height
    zero_travel: bool = False


@dataclass(frozen=True)
class Swarm:
    """The swarm after its iterations."""

    inp: SwarmInput
    positions: tuple[Point, ...]  # x_j at the end
    best: tuple[Point, ...]  # p_j, eq. (10)
    best_score: tuple[float, ...]  # S_j(p_j)
    g: Point  # eq. (11)
    g_score: float
    d_min: float = 0.5

    def choice(self, robot: str) -> str | None:
        """The open task `robot` fills maximising c_j,s / d(p_j, s) (ties: lower task id)."""
        return self.choices[robot]

    @cached_property
    def choices(self) -> dict[str, str | None]:
        """Every particle's choice, worked out once (the lead rule asks for all of them)."""
        return {r: self._choose(j) for j, r in enumerate(self.inp.robots)}

    def _choose(self, j: int) -> str | None:
        inp = self.inp
        best: tuple[float, str] | None = None
        for s, tid in enumerate(inp.tasks):
            if inp.c[j][s] <= 0.0:
                continue
            term = inp.c[j][s] / _dist(inp, self.best[j], s, self.d_min)
            if best is None or term > best[0]:  # tasks are sorted: the first wins a tie
                best = (term, tid)
        return best[1] if best else None


# ------------------------------------------------------------------------ the swarm, §3.3
def _dist(inp: SwarmInput, x: Point, s: int, d_min: float) -> float:
    if inp.zero_travel:  # every robot is already at every task: distance says nothing
        return d_min
    return max(distance(x, inp.targets[s]), d_min)


def score(inp: SwarmInput, j: int, x: Point, d_min: float) -> float:
    """Eq. (9): S_j(x) = sum over the open tasks s of c_j,s / max(d(x, s), d_min)."""
    return _score(_terms(inp, j), x, d_min, inp.zero_travel)


def _terms(inp: SwarmInput, j: int) -> tuple[tuple[float, float, float], ...]:
    """(c_j,s, x_s, y_s) of the tasks particle j scores (c_j,s > 0): eq. (9)'s terms."""
    return tuple((c, t[0], t[1]) for c, t in zip(inp.c[j], inp.targets) if c > 0.0)


def _score(terms: tuple[tuple[float, float, float], ...], x: Point, d_min: float,
           zero_travel: bool) -> float:
    if zero_travel:
        return sum(t[0] for t in terms) / d_min
    px, py = x
    return sum(c / max(math.hypot(px - tx, py - ty), d_min) for c, tx, ty in terms)


def clamp(x: Point, size: Point) -> Point:
    """A position inside the arena [0, width] x [0, height]."""
    return (min(max(x[0], 0.0), size[0]), min(max(x[1], 0.0), size[1]))


def velocity(v: Point, x: Point, p: Point, g: Point, r1: float, r2: float,
             o: PsoOptions, size: Point) -> Point:
    """§3.3: v(t+1) = w v(t) + c1 r1 (p(t) - x(t)) + c2 r2 (g(t) - x(t)), clamped to
    +-the arena's size per component (v_max: the survey gives none)."""
    a, b = o.c1 * r1, o.c2 * r2
    vx = o.w * v[0] + a * (p[0] - x[0]) + b * (g[0] - x[0])
    vy = o.w * v[1] + a * (p[1] - x[1]) + b * (g[1] - x[1])
    return (min(max(vx, -size[0]), size[0]), min(max(vy, -size[1]), size[1]))


def source(inp: SwarmInput, seed: int) -> random.Random:
    """The random source every robot shares for this swarm: the seed and the inputs' names
    (a str seed is hashed by SHA-512, the same in every process)."""
    return random.Random(f"pso|{seed}|{','.join(inp.robots)}|{','.join(inp.tasks)}")


def run_swarm(inp: SwarmInput, o: PsoOptions) -> Swarm:
    """Eqs. (8)-(11) and the velocity/position update, `o.iterations` times."""
    rng = source(inp, o.seed)
    n, size, zt = len(inp.robots), inp.size, inp.zero_travel
    terms = [_terms(inp, j) for j in range(n)]
    xs = [clamp(x, size) for x in inp.starts]  # eq. (8): the robots' own positions
    vs = [(rng.uniform(-size[0], size[0]), rng.uniform(-size[1], size[1])) for _ in range(n)]
    best = list(xs)
    best_s = [_score(terms[j], xs[j], o.d_min, zt) for j in range(n)]
    gj = _argmax(best_s)
    g, g_s = best[gj], best_s[gj]
    for _ in range(o.iterations):
        for j in range(n):
            r1, r2 = rng.random(), rng.random()
            vs[j] = velocity(vs[j], xs[j], best[j], g, r1, r2, o, size)
            xs[j] = clamp((xs[j][0] + vs[j][0], xs[j][1] + vs[j][1]), size)
            s = _score(terms[j], xs[j], o.d_min, zt)
            if s > best_s[j]:  # eq. (10): the best position this particle has had
                best[j], best_s[j] = xs[j], s
        gj = _argmax(best_s)  # eq. (11), over the whole swarm, once per iteration
        if best_s[gj] > g_s:
            g, g_s = best[gj], best_s[gj]
    return Swarm(inp, tuple(xs), tuple(best), tuple(best_s), g, g_s, o.d_min)


def _argmax(values: list[float]) -> int:
    return max(range(len(values)), key=values.__getitem__)  # (max keeps the first of equals)


# ------------------------------------------------------------------------ muster's inputs
def role_capability(rt: RobotType, caps: tuple[str, ...]) -> float:
    """c of a robot of type `rt` for a role needing `caps`: the type's rating of them (eq. (4)'s
    C_r,s from the mission); 1 for a role asking no capability (any robot does it fully). The
    survey's c for qlearn's reward too."""
    return rt.rating(caps) if caps else 1.0


def capability(mission: Mission, robot: str, task: Task) -> float:
    """c_j,s: `role_capability` of the first role of `task` the robot fills; 0 if none."""
    i = first_role(mission, robot, task.roles)
    if i < 0:
        return 0.0
    return role_capability(mission.robot_type(robot), task.roles[i].caps)


class Pso(Strategy):
    name = "pso"

    def __init__(self, view, options: PsoOptions | None = None):
        super().__init__(view, options or PsoOptions())
        self.runs = 0  # swarms computed (the memo missed), for tests
        self.caps: dict[tuple[str, str], float] = {}  # (robot type, task) -> c, eq. (4)

    def swarm_input(self) -> SwarmInput | None:
        """The swarm over the free alive robots this robot believes in, and the open tasks."""
        v, b, m = self.view, self.view.beliefs, self.view.mission
        free = list(b.free_robots())
        if v.me not in free:
            free = sorted(free + [v.me], key=robot_sort_key)
        tasks = sorted(staffable_tasks(m, b, v.classifier))
        if not tasks:
            return None
        objs = [as_now(b, b.tasks[t].task) for t in tasks]
        c = tuple(tuple(self._capability(r, t) * (FAILURE_MERIT if r in b.tasks[t].penalized
                                                  else 1.0) for t in tasks) for r in free)
        return SwarmInput(
            robots=tuple(free), starts=tuple(_round(b.peers[r].anchor) for r in free),
            tasks=tuple(tasks), targets=tuple(_round(m.task_start(t)) for t in objs), c=c,
            size=(m.arena.width, m.arena.height), zero_travel=m.zero_travel)

    def _capability(self, robot: str, tid: str) -> float:
        """c_j,s depends on the robot's type only: computed once per type and task."""
        m = self.view.mission
        key = (m.robot_by_id[robot].type, tid)
        got = self.caps.get(key)
        if got is None:
            got = self.caps[key] = capability(m, robot, m.task_by_id[tid])
        return got

    def swarm(self, inp: SwarmInput) -> Swarm:
        """The swarm for `inp`, memoised (a bounded dict: the oldest entry goes first)."""
        key = (inp, self.options)
        got = MEMO.get(key)
        if got is None:
            got = MEMO[key] = run_swarm(inp, self.options)
            self.runs += 1
            while len(MEMO) > MEMO_SIZE:
                MEMO.popitem(last=False)
        return got

    def select(self, now: float) -> Selection | None:
        inp = self.swarm_input()
        if inp is None:
            return None
        sw = self.swarm(inp)
        tid = sw.choice(self.view.me)
        if tid is None:
            return None
        # As greedy: of the free robots whose swarm choice is this task, the lowest (Table I
        # cost from its agreed place, robot id) leads; the others wait for its call.
        same = [r for r in inp.robots if sw.choice(r) == tid]
        return Selection(tid, lead=min(same, key=lambda r: self._rank(r, tid, now))
                         == self.view.me)

    def _rank(self, robot: str, tid: str, now: float) -> tuple[float, str]:
        v, b = self.view, self.view.beliefs
        task = as_now(b, b.tasks[tid].task)
        cost = task_cost(v.mission, v.mission.robot_type(robot), b.peers[robot].anchor,
                         now, now, task)
        return (round(cost, 6), robot_sort_key(robot))

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v, b = self.view, self.view.beliefs
        if auction.task not in v.classifier.suitable:
            return BidDecision(reason="unsuitable")
        if v.me in b.busy_robots():
            return BidDecision(reason="busy")
        role = first_role(v.mission, v.me, auction.roles)
        if role < 0:
            return BidDecision(reason="unsuitable")
        task = as_now(b, b.tasks[auction.task].task)
        cost = task_cost(v.mission, v.mission.robot_type(v.me), v.body.pos, now, now, task)
        if v.me in b.tasks[auction.task].penalized:
            cost += FAILURE_PENALTY  # it failed this task: the others first
        return BidDecision(role, cost)


def _round(p: Point) -> Point:
    return (round(p[0], PLACE_DIGITS), round(p[1], PLACE_DIGITS))


SPEC = StrategySpec(
    name="pso",
    summary="survey §3.3: a particle swarm of the free robots' positions; each pursues the "
            "task best for it at its personal best",
    make=lambda view, options: Pso(view, options), options=PsoOptions)

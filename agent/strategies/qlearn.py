"""qlearn: reinforcement-learning task selection, the survey's §3.4 (file 001; issue 14).
The learning itself (eq. (1), eq. (12), the reward) is in agent.strategies.qlearn_learning.

The survey, quoted: "the epsilon-greedy algorithm is utilized ... Each robot maintains a
Q-value table Q(s,a), where s represents the current state of the robot, and a represents the
actions associated with available subtasks. ... These robots were tasked with moving towards 5
subtasks, selecting based on their proximity to the subtasks. We conducted a set of 20
iterations ... A notable limitation of RL is its prolonged learning duration, hindering
convergence within the initial 20 iterations. To address this, we extended the number of
iterations to a range of 80 to 100." Its objective for the same scenario (§3.3, eq. (9)) is
"the ratio of each robot's capability for a subtask to its distance from that subtask".

muster's reading, decentralized but consistent (as dptss's robots compute the same rough
schedule): at a decision of a free robot, it runs the learning for every free alive robot it
believes in (itself among them) as independent learners, on
- state s: the robot's place, the task it stands at (the last it was seen achieving) or "start";
- actions: the open tasks (agent.classify.staffable_tasks) it can fill a role of (one it was
  penalised for at FAILURE_MERIT of its merit: others first), nearest first, then by task id (the ties of eq. (1)'s argmax, §3: proximity);
- reward: c / max(d, min_distance), c the robot type's rating of the role's capabilities (the
  survey's c_r,s, eq. (4), here from the mission; 1 for a role that needs none), d from its
  anchor (the end of its last task, where every robot agrees it is) to the task's start, for
  the k_a best of those that chose a task a needing k_a robots; `crowding` for the others.
The random source is shared, not View.rng: seeded from the option `seed` and the learning's
inputs (the free robots, the open tasks), never from the time, and the tables start at zero at
every decision. The result is a pure function of the beliefs, so robots that believe the same
agree on every robot's choice even when they decide at different times. Each robot pursues its
own argmax; of the free robots whose choice is the same task, the lowest (Table I cost, robot
id) leads its auction and the others wait for its call. Every free robot able to fill a role
bids its Table I cost (the core awards the lowest).

The survey gives no value for alpha, gamma or epsilon: they are options (0.5, 0.5, 0.2), as
are the episodes (20: the survey's 20 iterations; it needed 80-100 to converge).
Not expressed: the survey's robots learn over their lifetime; here learning restarts at every
decision, so a learner never acts from s' = a and the discounted term of eq. (12) stays 0.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from missions.model import Point, Task, distance
from missions.roles import first_role

from ..beliefs import OpenAuction
from ..classify import staffable_tasks
from ..coalition import robot_sort_key
from ..costs import FAILURE_MERIT, task_cost
from ..strategy import BidDecision, Selection, Strategy
from . import StrategySpec
from .acquiescence import as_now
from .pso import role_capability
from .qlearn_learning import Learner, Params, joint_choice, learn

START = "start"  # the place of a robot that has achieved nothing yet
MEMO_SIZE = 256  # learnings kept (every robot of a `muster sim` process shares them)


@dataclass(frozen=True)
class QlearnOptions:
    episodes: int = 20  # §3.4: "20 iterations" (80 to 100 to converge)
    alpha: float = 0.5  # eq. (12)'s learning rate (the survey gives none)
    gamma: float = 0.5  # eq. (12)'s discount factor (the survey gives none)
    epsilon: float = 0.2  # eq. (1)'s exploration probability (the survey gives none)
    crowding: float = 0.0  # reward of a robot beyond the robots its task needs
    min_distance: float = 1.0  # m: d_min of c / max(d, d_min) (a robot standing at the task)
    seed: int = 0  # of the shared random source, with the learning's inputs

    @property
    def params(self) -> Params:
        return Params(self.episodes, self.alpha, self.gamma, self.epsilon, self.crowding)


# The learning is a pure function of its inputs: memoized per inputs, shared by the cores of
# one process (a `muster sim` run's robots that believe the same ask the same question).
_MEMO: dict[tuple, dict[str, str]] = {}


def learned_choices(learners: tuple[Learner, ...], need: tuple[tuple[str, int], ...],
                    options: QlearnOptions, free: tuple[str, ...]) -> dict[str, str]:
    """robot -> the task it exploits after learning (memoized)."""
    key = (learners, need, options, free)
    got = _MEMO.get(key)
    if got is None:
        tasks = ",".join(sorted(t for t, _ in need))
        rng = random.Random(f"qlearn|{options.seed}|{','.join(free)}|{tasks}")
        tables = learn(learners, dict(need), options.params, rng)
        got = joint_choice(tables, learners)
        if len(_MEMO) >= MEMO_SIZE:
            _MEMO.clear()
        _MEMO[key] = got
    return got


class Qlearn(Strategy):
    name = "qlearn"

    def __init__(self, view, options: QlearnOptions | None = None):
        super().__init__(view, options or QlearnOptions())

    # ------------------------------------------------------------------ what it learns from
    def places(self) -> dict[str, str]:
        """robot -> the task it stands at: the latest achieved that the world saw it work."""
        done = sorted((s.achieved_at, t) for t, s in self.view.beliefs.tasks.items()
                      if s.achieved)
        out: dict[str, str] = {}
        for _, t in done:
            for r in self.view.beliefs.tasks[t].world_robots:
                out[r] = t
        return out

    def learner(self, robot: str, place: str, open_tasks: list[str]) -> Learner:
        """Robot `robot`'s actions (the open tasks it can fill; one it failed at FAILURE_MERIT), nearest
        first, and their merit c / max(d, d_min)."""
        v, b = self.view, self.view.beliefs
        rt = v.mission.robot_type(robot)
        pos = b.peers[robot].anchor
        scored = []
        for t in open_tasks:
            task = b.tasks[t].task
            role = first_role(v.mission, robot, task.roles)
            if role < 0:
                continue
            d = distance(pos, v.mission.task_start(as_now(b, task)))
            c = role_capability(rt, task.roles[role].caps)
            if robot in b.tasks[t].penalized:  # it failed it: others first, it if nobody else
                c *= FAILURE_MERIT
            scored.append((round(d, 9), t, c / max(d, self.options.min_distance)))
        scored.sort()
        return Learner(robot, place, tuple(t for _, t, _ in scored),
                       tuple(m for _, _, m in scored))

    def choices(self) -> dict[str, str]:
        """Every free robot's learned choice, as every robot believing the same computes it."""
        v, b = self.view, self.view.beliefs
        free = b.free_robots()
        open_tasks = sorted(staffable_tasks(v.mission, b, v.classifier))
        places = self.places()
        learners = tuple(j for j in (self.learner(r, places.get(r, START), open_tasks)
                                     for r in free) if j.actions)
        need = tuple((t, sum(r.count for r in b.tasks[t].task.roles)) for t in open_tasks)
        return learned_choices(learners, need, self.options, free)

    # ------------------------------------------------------------------ the core's questions
    def select(self, now: float) -> Selection | None:
        v = self.view
        chosen = self.choices()
        tid = chosen.get(v.me)
        if tid is None:
            return None
        # Of the free robots whose choice is this task, the lowest (cost, id) leads its
        # auction (as greedy's): the others wait for its call instead of flooding the team.
        task = v.beliefs.tasks[tid].task
        same = [r for r, t in chosen.items() if t == tid]
        lead = min(same, key=lambda r: (self._cost(r, v.beliefs.peers[r].anchor, task, now),
                                        robot_sort_key(r)))
        return Selection(tid, lead=lead == v.me)

    def _cost(self, robot: str, pos: Point, task: Task, now: float) -> float:
        """Table I cost of a free robot from `pos` (rounded: robots compare it alike)."""
        m = self.view.mission
        return round(task_cost(m, m.robot_type(robot), pos, now, now,
                               as_now(self.view.beliefs, task)), 9)

    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        v = self.view
        if auction.task not in v.classifier.suitable:
            return BidDecision(reason="unsuitable")
        if v.me in v.beliefs.busy_robots():
            return BidDecision(reason="busy")
        role = first_role(v.mission, v.me, auction.roles)
        if role < 0:
            return BidDecision(reason="unsuitable")
        return BidDecision(role, self._cost(v.me, v.body.pos, v.beliefs.tasks[auction.task].task,
                                            now))


SPEC = StrategySpec(
    name="qlearn",
    summary="survey §3.4: epsilon-greedy Q-learning of the free robots' task choices, "
            "reward capability over distance",
    make=lambda view, options: Qlearn(view, options),
    options=QlearnOptions)

"""The learning of the `qlearn` strategy: independent epsilon-greedy Q-learners (the survey,
file 001, §3.4), one per free robot, each choosing among the open tasks it can fill.

What the survey says, quoted: "Each robot maintains a Q-value table Q(s,a), where s represents
the current state of the robot, and a represents the actions associated with available
subtasks. To select an action, the robot ... explores a random action with probability eps and
exploits the action with the highest Q-value with probability 1-eps (eq. 1). ... after
executing an action and observing a reward, the robot updates its Q-value for the taken action:
(12) Q(s,a) <- Q(s,a) + alpha [r + gamma max_a' Q(s',a') - Q(s,a)]". Its reward is not given;
muster takes the survey's own objective for these robots, PSO's eq. (9), capability over
distance: r = c_j,a / max(d_j,a, d_min) for a robot among the k_a best (by c/d) of those that
chose a (k_a the robots a needs), a crowding reward for the rest (the robot is wasted there).

Everything here is a pure function of its arguments (the random source is passed in), so that
every robot that runs it on the same inputs learns the same tables.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ..coalition import robot_sort_key

# Q(s, a) as state -> action -> value; absent = 0 (a learner never acts from most states)
Table = dict[str, dict[str, float]]


@dataclass(frozen=True)
class Learner:
    """One robot's learning problem: where it stands and what it may choose."""

    robot: str
    place: str  # its state s: the task it stands at (its last achieved), or "start"
    actions: tuple[str, ...]  # open tasks it can fill, nearest first, then by task id
    merit: tuple[float, ...]  # c_j,a / max(d_j,a, d_min), per action


@dataclass(frozen=True)
class Params:
    """The survey gives no values for any of these (§3.4): they are the strategy's options."""

    episodes: int = 20  # §3.4: 20 iterations (it needed 80 to 100 to converge)
    alpha: float = 0.5  # learning rate of eq. (12)
    gamma: float = 0.5  # discount factor of eq. (12)
    epsilon: float = 0.2  # exploration probability of eq. (1)
    crowding: float = 0.0  # the reward of a robot beyond the k_a best at its task


def greedy_action(q: Table, s: str, actions: Sequence[str]) -> str:
    """argmax_a Q(s, a); `actions` are in tie order (§3: "selecting based on their
    proximity"), and max keeps the first of equals."""
    row = q.get(s)
    return max(actions, key=lambda a: row.get(a, 0.0)) if row else actions[0]


def epsilon_greedy(q: Table, s: str, actions: Sequence[str], epsilon: float,
                   rng: random.Random) -> str:
    """Eq. (1): a random action with probability epsilon, else the greedy one. Two draws
    every time, whatever the outcome, so that one learner's choice does not shift the
    stream of the next."""
    explore = rng.random() < epsilon
    pick = int(rng.random() * len(actions))
    return actions[pick] if explore else greedy_action(q, s, actions)


def q_update(q: Table, s: str, a: str, r: float, s2: str, next_actions: Iterable[str],
             alpha: float, gamma: float) -> float:
    """Eq. (12), in place; returns the new Q(s, a). max over no action is 0 (a last task)."""
    row2 = q.get(s2)
    future = max((row2.get(b, 0.0) for b in next_actions), default=0.0) if row2 else 0.0
    row = q.setdefault(s, {})
    old = row.get(a, 0.0)
    row[a] = new = old + alpha * (r + gamma * future - old)
    return new


def rewards(choices: Mapping[str, str], merit: Mapping[tuple[str, str], float],
            need: Mapping[str, int], crowding: float) -> dict[str, float]:
    """Each robot's reward for its choice: its merit c/d when it is among the need[a] best
    (by merit, ties to the lower robot) of those that chose a, else `crowding`."""
    by_task: dict[str, list[str]] = {}
    for robot, a in choices.items():
        by_task.setdefault(a, []).append(robot)
    out: dict[str, float] = {}
    for a, robots in by_task.items():
        if len(robots) <= need[a]:  # (no crowding: no ranking needed)
            out.update((r, merit[(r, a)]) for r in robots)
            continue
        ranked = sorted(robots, key=lambda r: (-merit[(r, a)], robot_sort_key(r)))
        for n, r in enumerate(ranked):
            out[r] = merit[(r, a)] if n < need[a] else crowding
    return out


def learn(learners: Sequence[Learner], need: Mapping[str, int], params: Params,
          rng: random.Random) -> dict[str, Table]:
    """Every learner's table after `params.episodes` episodes, each starting from zero. In an
    episode every learner picks by eq. (1) from its place (in the given order), the rewards
    follow from the joint choice, and each updates by eq. (12) with s' = the chosen task."""
    tables: dict[str, Table] = {j.robot: {} for j in learners}
    merit = {(j.robot, a): m for j in learners for a, m in zip(j.actions, j.merit)}
    for _ in range(params.episodes):
        choices = {j.robot: epsilon_greedy(tables[j.robot], j.place, j.actions,
                                           params.epsilon, rng) for j in learners}
        got = rewards(choices, merit, need, params.crowding)
        for j in learners:
            a = choices[j.robot]
            rest = (b for b in j.actions if b != a)  # from a's place: the other open tasks
            q_update(tables[j.robot], j.place, a, got[j.robot], a, rest, params.alpha,
                     params.gamma)
    return tables


def joint_choice(tables: Mapping[str, Table], learners: Sequence[Learner]) -> dict[str, str]:
    """What every learner exploits after learning: argmax_a Q(s, a), ties as in eq. (1)."""
    return {j.robot: greedy_action(tables[j.robot], j.place, j.actions) for j in learners}


def total_reward(choice: Mapping[str, str], learners: Sequence[Learner],
                 need: Mapping[str, int], crowding: float = 0.0) -> float:
    """The team's reward for a joint choice (what learning should raise)."""
    merit = {(j.robot, a): m for j in learners for a, m in zip(j.actions, j.merit)}
    return sum(rewards(choice, merit, need, crowding).values())

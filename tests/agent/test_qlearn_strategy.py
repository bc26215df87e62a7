"""The `qlearn` strategy (the survey's §3.4, issue 14): eq. (1) exploiting and exploring from
the shared seeded source, one update of eq. (12) worked by hand, the crowding reward, a
learning that earns the team more than choosing the nearest task, determinism for a seed and
another choice for another seed, the cost of a 50-robot learning, and runs of `muster sim`:
every robot agreeing on the choices, missions achieved under latency, duplicates and a kill."""

from __future__ import annotations

import math
import random

import pytest

from agent import strategies
from agent.strategies import qlearn
from agent.strategies.qlearn import QlearnOptions, learned_choices
from agent.strategies.qlearn_learning import (Learner, Params, epsilon_greedy, greedy_action,
                                              joint_choice, learn, q_update, rewards,
                                              total_reward)
from agent.strategy import CoreConfig
from missions.generate import random_mission
from missions.loader import load_mission
from monitor.invariants import check
from muster.sim.engine import SimOptions, Simulation, simulate
from tests.monitor.statekit import ROOT

FAST = CoreConfig(status_period=0.0, status_on_change=False)


def layout(robots: int, tasks: int, seed: int, spread: float = 1.0
           ) -> tuple[tuple[Learner, ...], dict[str, int]]:
    """Robots scattered in a `spread`-metre square by the origin, tasks every 2 m along x,
    each needing 2 robots; capabilities drawn as the survey's eq. (4), uniform(0.1, 1)."""
    rnd = random.Random(seed)
    places = {f"t{k}": (2.0 * k, 0.0) for k in range(tasks)}
    out = []
    for n in range(robots):
        x, y, c = rnd.uniform(0, spread), rnd.uniform(0, spread), rnd.uniform(0.1, 1)
        scored = sorted((round(math.dist((x, y), p), 9), t, c / max(math.dist((x, y), p), 1.0))
                        for t, p in places.items())
        out.append(Learner(f"r{n + 1}", "start", tuple(t for _, t, _ in scored),
                           tuple(m for _, _, m in scored)))
    return tuple(out), {t: 2 for t in places}


def overfilled(choice: dict[str, str], need: dict[str, int]) -> int:
    """Robots beyond what their chosen task needs."""
    return sum(max(0, list(choice.values()).count(t) - n) for t, n in need.items())


# ------------------------------------------------------------------------------- eq. (1)
def test_with_epsilon_0_a_robot_always_exploits_the_best_q_value():
    q = {"start": {"a": 0.1, "b": 0.7, "c": 0.3}}
    rng = random.Random(5)
    assert {epsilon_greedy(q, "start", ("a", "b", "c"), 0.0, rng) for _ in range(200)} == {"b"}


def test_with_epsilon_1_it_explores_every_action_from_the_seeded_source():
    q = {"start": {"a": 0.1, "b": 0.7, "c": 0.3}}
    picks = [epsilon_greedy(q, "start", ("a", "b", "c"), 1.0, random.Random(5))
             for _ in range(3)]
    assert len(set(picks)) == 1  # the same seed, the same draw
    rng = random.Random(5)
    drawn = [epsilon_greedy(q, "start", ("a", "b", "c"), 1.0, rng) for _ in range(300)]
    assert set(drawn) == {"a", "b", "c"} and drawn.count("b") < 150  # uniform, not greedy


def test_ties_of_the_argmax_go_to_the_first_action_the_nearest():
    assert greedy_action({}, "start", ("near", "far")) == "near"
    assert greedy_action({"start": {"near": 0.5, "far": 0.5}}, "start", ("near", "far")) == "near"


# ------------------------------------------------------------------------------- eq. (12)
def test_one_update_of_eq_12_worked_by_hand():
    q = {"start": {"a": 1.0}, "a": {"b": 4.0, "c": 2.0}}
    # 1 + 0.5 * (2 + 0.5 * max(4, 2) - 1) = 2.5
    assert q_update(q, "start", "a", 2.0, "a", ("b", "c"), 0.5, 0.5) == pytest.approx(2.5)
    assert q["start"]["a"] == pytest.approx(2.5) and q["a"] == {"b": 4.0, "c": 2.0}
    # from a last task (no action left) the future is 0: 0 + 0.5 * (2 + 0 - 0) = 1
    assert q_update(q, "start", "z", 2.0, "z", (), 0.5, 0.5) == pytest.approx(1.0)


def test_only_the_robots_a_task_needs_earn_its_reward_the_rest_the_crowding_one():
    merit = {("r1", "t"): 0.5, ("r2", "t"): 0.9, ("r10", "t"): 0.9, ("r3", "u"): 0.2}
    got = rewards({"r1": "t", "r2": "t", "r10": "t", "r3": "u"}, merit, {"t": 2, "u": 1}, -0.3)
    # the two best at t earn their merit (r2 before r10 at equal merit: robot order)
    assert got == {"r2": 0.9, "r10": 0.9, "r1": -0.3, "r3": 0.2}
    got = rewards({"r1": "t", "r2": "t", "r10": "t"}, merit, {"t": 1}, 0.0)
    assert got == {"r2": 0.9, "r10": 0.0, "r1": 0.0}


# ------------------------------------------------------------------------------- learning
@pytest.mark.parametrize("seed", range(5))
def test_learning_spreads_a_crowd_over_the_tasks_and_earns_more_than_the_nearest(seed):
    """10 robots within a metre of t0, 5 tasks needing 2 each: after 0 episodes every robot
    exploits the nearest task (8 wasted at t0); after 100 the joint greedy choice wastes fewer
    and earns the team more. With alpha = 0 (eq. (12) learning nothing) it would not."""
    learners, need = layout(10, 5, seed)
    before = joint_choice(learn(learners, need, Params(episodes=0), random.Random(0)), learners)
    assert overfilled(before, need) == 8
    after = joint_choice(learn(learners, need, Params(episodes=100), random.Random(0)),
                         learners)
    assert overfilled(after, need) < overfilled(before, need)
    assert total_reward(after, learners, need) > total_reward(before, learners, need)
    frozen = joint_choice(learn(learners, need, Params(episodes=100, alpha=0.0),
                                random.Random(0)), learners)
    assert frozen == before


def test_the_same_inputs_and_seed_learn_the_same_choice_and_another_seed_another():
    learners, need = layout(10, 5, 0)
    free = tuple(j.robot for j in learners)
    needs = tuple(need.items())
    qlearn._MEMO.clear()
    first = learned_choices(learners, needs, QlearnOptions(), free)
    qlearn._MEMO.clear()
    assert learned_choices(learners, needs, QlearnOptions(), free) == first
    others = [learned_choices(learners, needs, QlearnOptions(seed=s), free) for s in (1, 2, 3)]
    assert any(o != first for o in others)


def test_options_are_the_registry_s():
    spec, opts = strategies.resolve("qlearn", ["episodes=100", "epsilon=0.1", "seed=3"])
    assert (opts.episodes, opts.epsilon, opts.seed, opts.alpha) == (100, 0.1, 3, 0.5)
    assert strategies.to_pairs(spec, opts) == ["episodes=100", "epsilon=0.1", "seed=3"]


def test_every_option_is_in_docs_core_md():
    import dataclasses
    from pathlib import Path
    text = (Path(__file__).parents[2] / "docs/core.md").read_text(encoding="utf-8")
    row = next(line for line in text.splitlines() if line.startswith("| `qlearn` |"))
    for f in dataclasses.fields(QlearnOptions):
        assert f"`{f.name}` ({f.default}" in row, f.name


def test_every_robot_computes_the_same_choices_and_one_leads_each_chosen_task():
    mission = load_mission(ROOT / "missions/heavy-boxes.toml")
    sim = Simulation(mission, SimOptions(strategy="qlearn", seed=1, config=FAST,
                                         max_time=5000.0))
    seen: list[list] = []
    original = qlearn.Qlearn.select

    def spy(self, now):
        got = original(self, now)
        seen.append([now, self.view.me, self.choices(), got])
        return got

    qlearn.Qlearn.select = spy
    try:
        r = sim.run()
    finally:
        qlearn.Qlearn.select = original
    assert r.achieved and check(r.events, mission) == []
    at_start = [(me, c, sel) for now, me, c, sel in seen if now == 0.0]
    assert len(at_start) == len(mission.robots)
    assert len({tuple(sorted(c.items())) for _, c, _ in at_start}) == 1
    chosen = at_start[0][1]
    assert len(set(chosen.values())) < len(chosen)  # (some robots share a task)
    for me, _, sel in at_start:
        assert sel.task == chosen[me]
    leads = sorted(sel.task for _, _, sel in at_start if sel.lead)
    assert leads == sorted(set(chosen.values()))  # one lead per chosen task


@pytest.mark.parametrize("seed", [3, 11, 42])
def test_random_missions_are_achieved_under_latency_duplicates_reordering_and_a_kill(seed):
    mission = random_mission(7, 6, seed=seed)
    robot = mission.robots[seed % len(mission.robots)].id
    for kills in ((), ((robot, 12.0),)):
        r = simulate(mission, SimOptions(strategy="qlearn", seed=seed, latency=(0.0, 0.05),
                                         duplicate=0.05, reorder=0.05, duration_noise=0.3,
                                         kills=kills, max_time=3000.0, config=FAST))
        assert check(r.events, mission) == [], (seed, kills)
        assert kills or r.achieved

"""The pool-mode look-ahead's genetic search: feasible, deterministic, never worse than the LFT
list, and closer to a j60 instance's best known makespan than sampling with the same budget."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from agent.lookahead import make_plan
from agent.sgs import Justifier, activity_list, improve, latest_finish, makespan, serial_sgs
from agent.sgs_ga import GA_MIN_PASSES, budget, crossover, evolve, mutate, search
from agent.beliefs import Beliefs
from agent.classify import Classifier
from missions.psplib import DATA_DIR, parse_sm, to_mission

from test_lookahead import check_feasible, problems


def lft_justified(prob) -> float:
    succs = prob.succs()
    start = serial_sgs(prob, activity_list(prob, latest_finish(prob, succs), succs))
    return makespan(prob, Justifier(prob, succs).justify(start))


def precedence_feasible(prob, order: list[int]) -> bool:
    pos = {j: i for i, j in enumerate(order)}
    return sorted(order) == list(range(len(prob.jobs))) and all(
        pos[p] < pos[j] for j, job in enumerate(prob.jobs) for p in job.preds)


@settings(max_examples=100, deadline=None)
@given(prob=problems(), seed=st.integers(0, 1000))
def test_crossover_and_mutation_keep_activity_lists_precedence_feasible(prob, seed):
    rng = random.Random(seed)
    succs = prob.succs()
    lft = latest_finish(prob, succs)
    mother = activity_list(prob, lft, succs, rng)
    father = activity_list(prob, lft, succs, rng)
    child = crossover(mother, father, rng)
    assert precedence_feasible(prob, child)
    mutate(child, [frozenset(j.preds) for j in prob.jobs], 0.5, rng)
    assert precedence_feasible(prob, child)


@settings(max_examples=100, deadline=None)
@given(prob=problems(), seed=st.integers(0, 1000))
def test_evolve_is_feasible_deterministic_and_never_worse_than_the_lft_list(prob, seed):
    best, ms = evolve(prob, 60, seed, pop_size=6)
    check_feasible(prob, best)
    assert ms == makespan(prob, best)
    assert ms <= lft_justified(prob) + 1e-9
    assert evolve(prob, 60, seed, pop_size=6) == (best, ms)


def j60_problem():
    m = to_mission(parse_sm(str(DATA_DIR / "j60" / "j6029_1.sm")))
    b = Beliefs(m, m.robots[0].id)
    b.alive = {r.id for r in m.robots}
    return b


def test_a_first_plan_on_j60_comes_closer_to_the_best_known_than_sampling():
    # j6029_1: best known 103 (j60hrs.sm); 400 sampled passes stop at 115, the GA at 107.
    b = j60_problem()
    plan = make_plan(b, Classifier(b), 0.0, 400)
    assert plan.mode == "pool"
    assert plan.makespan <= 110.0


@settings(max_examples=30, deadline=None)
@given(prob=problems(), seed=st.integers(0, 1000))
def test_repairs_keep_the_cheap_sampling_and_first_plans_scale_with_the_problem(prob, seed):
    assert GA_MIN_PASSES > 8  # dptss repair_passes
    assert search(prob, 8, seed) == improve(prob, 8, seed)
    assert budget(400, 10) == 400 and budget(400, 60) == 1200 and budget(400, 120) == 2400

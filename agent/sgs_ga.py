"""A genetic search over activity lists for the pool-mode look-ahead (a first plan's budget).

Hartmann's activity-list GA (Hartmann 1998: two-point order crossover, adjacent-swap mutation,
ranking selection over parents and children), each child decoded by the serial SGS and then
justified (forward-backward improvement, Valls, Ballestin and Quintanilla 2005), with the
justified schedule's start order written back into the child (the order that decodes to it).
The budget is a count of decoded schedules, not a wall-clock limit, so that every robot with
the same beliefs draws the same children and finds the same plan.
"""

from __future__ import annotations

import random

from .sgs import EPS, Justifier, Problem, activity_list, improve, latest_finish, makespan
from .sgs import serial_sgs

Individual = tuple[float, list[int], list[float]]  # (makespan, activity list, starts)
GA_MIN_PASSES = 100  # fewer passes (a repair) keep to biased sampling: too few for generations
POP_SIZE = 40


def budget(passes: int, jobs: int) -> int:
    """Schedules a search of `passes` decodes for `jobs` activities: `passes` per 20 of them,
    never fewer than `passes` (larger problems need more schedules to come as close; on j60,
    600 schedules came to 0.74 % of the best known makespans, 1200 to 0.55 %)."""
    return max(passes, passes * jobs // 20)


def search(prob: Problem, passes: int, seed: int,
           lower_bound: float | None = None) -> tuple[list[float], float]:
    """The pool-mode look-ahead's search: the GA for a first plan's budget, the sampling of
    `sgs.improve` for a repair's few passes."""
    if passes < GA_MIN_PASSES:
        return improve(prob, passes, seed, lower_bound=lower_bound)
    return evolve(prob, budget(passes, len(prob.jobs)), seed, lower_bound=lower_bound)


def crossover(mother: list[int], father: list[int], rng: random.Random) -> list[int]:
    """Hartmann's two-point crossover: the mother's head, the father's order for the middle,
    the mother's order for the rest. Precedence-feasible when both parents are."""
    n = len(mother)
    q1, q2 = sorted(rng.sample(range(n + 1), 2)) if n > 1 else (0, n)
    child = mother[:q1]
    taken = set(child)
    for j in father:
        if len(child) >= q2:
            break
        if j not in taken:
            child.append(j)
            taken.add(j)
    child.extend(j for j in mother if j not in taken)
    return child


def mutate(order: list[int], preds: list[frozenset[int]], rate: float,
           rng: random.Random) -> None:
    """Swap neighbours with probability `rate` where that keeps the list precedence-feasible."""
    for i in range(len(order) - 1):
        if rng.random() < rate and order[i] not in preds[order[i + 1]]:
            order[i], order[i + 1] = order[i + 1], order[i]


def evolve(prob: Problem, budget: int, seed: int, lower_bound: float | None = None,
           pop_size: int = POP_SIZE, patience: int | None = None,
           mutation: float = 0.05) -> tuple[list[float], float]:
    """Best schedule of a GA run decoding at most `budget` schedules (each justified).

    The LFT list's justified schedule is in the first population and ranking selection keeps
    the best found, so the result is never worse than it. Stops at `lower_bound`, or after
    `patience` children (default: half the budget) without a better makespan.
    """
    succs = prob.succs()
    lft = latest_finish(prob, succs)
    just = Justifier(prob, succs)
    preds = [frozenset(j.preds) for j in prob.jobs]
    rng = random.Random(seed)
    stale_limit = patience if patience is not None else budget // 2
    target = lower_bound + EPS if lower_bound is not None else float("-inf")

    def decode(order: list[int]) -> Individual:
        start = just.justify(serial_sgs(prob, order))
        return makespan(prob, start), just.start_order(start), start

    best = decode(activity_list(prob, lft, succs))
    pop = [best]
    used = 1
    # The first population: regret-biased random samples around the LFT rule (Drexl 1991).
    while len(pop) < pop_size and used < budget and best[0] > target:
        ind = decode(activity_list(prob, lft, succs, rng))
        used += 1
        pop.append(ind)
        if ind[0] < best[0] - EPS:
            best = ind
    stale = 0
    while used < budget and best[0] > target and stale < stale_limit and len(pop) > 1:
        rng.shuffle(pop)
        children: list[Individual] = []
        for a in range(0, len(pop) - 1, 2):
            for mother, father in ((pop[a], pop[a + 1]), (pop[a + 1], pop[a])):
                if used >= budget:
                    break
                order = crossover(mother[1], father[1], rng)
                mutate(order, preds, mutation, rng)
                child = decode(order)
                used += 1
                children.append(child)
                if child[0] < best[0] - EPS:
                    best, stale = child, 0
                else:
                    stale += 1
        # Ranking: the best of parents and children survive; children first on ties, so
        # the population keeps moving across plateaus of equal makespan.
        pool = children + pop
        pool.sort(key=lambda ind: ind[0])
        pop = pool[:pop_size]
    return best[2], best[0]

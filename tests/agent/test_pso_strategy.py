"""The `pso` strategy (the survey's §3.3, issue 14): eq. (9)'s score, the personal and global
bests of eqs. (10) and (11) on a 2-robot/2-task swarm worked by hand, the velocity update with
r1, r2 from the seeded source, clamping, the choice and lead rules, determinism for a seed,
the bounded memo, and what the swarm does on a survey-like mission (§3: robots of high, medium
and low capability, five subtasks)."""

from __future__ import annotations

import random

import pytest

from agent.strategies import pso
from agent.strategies.pso import PsoOptions, Swarm, SwarmInput, run_swarm, score, source
from agent.strategy import Selection
from missions.loader import loads_mission
from missions.model import distance
from monitor.invariants import check
from muster.sim.engine import SimOptions, simulate
from protocol.messages import Auction

from agent_kit import QUIET, bodies, started_core

# robots r1 at (0, 0), r2 at (4, 0); tasks a at (0, 3), b at (4, 3)
HAND = SwarmInput(robots=("r1", "r2"), starts=((0.0, 0.0), (4.0, 0.0)), tasks=("a", "b"),
                  targets=((0.0, 3.0), (4.0, 3.0)), c=((1.0, 0.5), (0.5, 0.5)),
                  size=(10.0, 10.0))


# ------------------------------------------------------------------- eqs. (9), (10), (11)
def test_the_score_is_the_sum_of_capability_over_distance():
    # eq. (9) at r1's start: 1.0 / 3 + 0.5 / 5 (b is a 3-4-5 triangle away)
    assert score(HAND, 0, (0.0, 0.0), 0.5) == pytest.approx(1 / 3 + 0.1)
    assert score(HAND, 1, (4.0, 0.0), 0.5) == pytest.approx(0.5 / 5 + 0.5 / 3)
    # on top of a: its distance is d_min, not 0
    assert score(HAND, 0, (0.0, 3.0), 0.5) == pytest.approx(1.0 / 0.5 + 0.5 / 4)
    # a task the robot cannot do (c = 0) adds nothing
    none = SwarmInput(**{**HAND.__dict__, "c": ((1.0, 0.0), (0.0, 0.0))})
    assert score(none, 0, (0.0, 0.0), 0.5) == pytest.approx(1 / 3)
    assert score(none, 1, (4.0, 0.0), 0.5) == 0.0


def test_without_iterations_the_bests_are_the_starts_and_g_the_best_robot():
    sw = run_swarm(HAND, PsoOptions(iterations=0))
    assert sw.best == HAND.starts  # eq. (10) before any move: x_j(0)
    assert sw.best_score == pytest.approx((1 / 3 + 0.1, 0.1 + 0.5 / 3))
    assert sw.g == (0.0, 0.0) and sw.g_score == pytest.approx(1 / 3 + 0.1)  # eq. (11): r1


def test_one_iteration_draws_r1_r2_from_the_seeded_source_and_keeps_the_bests():
    o = PsoOptions(iterations=1, seed=3)
    sw = run_swarm(HAND, o)
    rng = source(HAND, 3)  # the same draws, in the same order: v(0), then r1, r2 per robot
    v0 = [(rng.uniform(-10, 10), rng.uniform(-10, 10)) for _ in range(2)]
    g = (0.0, 0.0)  # r1's start, the global best before the iteration
    for j, x in enumerate(HAND.starts):
        r1, r2 = rng.random(), rng.random()
        v = pso.velocity(v0[j], x, x, g, r1, r2, o, HAND.size)  # p_j(0) = x_j(0)
        assert sw.positions[j] == pso.clamp((x[0] + v[0], x[1] + v[1]), HAND.size)
        s_new, s_old = score(HAND, j, sw.positions[j], 0.5), score(HAND, j, x, 0.5)
        assert sw.best[j] == (sw.positions[j] if s_new > s_old else x)  # eq. (10)
        assert sw.best_score[j] == max(s_new, s_old)
    j = max(range(2), key=lambda k: sw.best_score[k])
    assert sw.g == sw.best[j] and sw.g_score == max(sw.best_score)  # eq. (11)


def test_the_velocity_update_and_clamping():
    o = PsoOptions(w=0.7, c1=1.5, c2=1.5)
    # 0.7 * (1, 0) + 1.5 * 0.5 * ((2, 0) - 0) + 1.5 * 0.25 * ((0, 4) - 0)
    assert pso.velocity((1.0, 0.0), (0.0, 0.0), (2.0, 0.0), (0.0, 4.0), 0.5, 0.25, o,
                        (10.0, 10.0)) == pytest.approx((2.2, 1.5))
    # a velocity beyond the arena's size is cut to it (v_max)
    assert pso.velocity((50.0, -50.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 0.0, 0.0, o,
                        (10.0, 5.0)) == (10.0, -5.0)
    assert pso.clamp((-1.0, 12.0), (10.0, 10.0)) == (0.0, 10.0)
    assert pso.clamp((3.0, 4.0), (10.0, 10.0)) == (3.0, 4.0)
    sw = run_swarm(HAND, PsoOptions(iterations=20, seed=5))
    assert all(0 <= x <= 10 and 0 <= y <= 10 for x, y in sw.positions + sw.best)


# ----------------------------------------------------------------------------- the choice
def fixed(best: tuple, c=HAND.c) -> Swarm:
    inp = SwarmInput(**{**HAND.__dict__, "c": c})
    return Swarm(inp, best, best, (0.0, 0.0), best[0], 0.0)


def test_a_robot_pursues_the_task_best_for_it_at_its_personal_best():
    sw = fixed(((0.0, 2.0), (4.0, 2.5)))
    assert sw.choice("r1") == "a"  # 1.0 / 1 against 0.5 / sqrt(17)
    assert sw.choice("r2") == "b"  # 0.5 / 0.5 against 0.5 / 4.03
    # a high enough rating beats nearness: r1 at b's side still takes a
    assert fixed(((3.0, 3.0), (4.0, 2.5)), c=((1.0, 0.2), (0.5, 0.5))).choice("r1") == "a"


def test_ties_go_to_the_lower_task_id_and_a_task_it_cannot_do_is_never_chosen():
    sw = fixed(((2.0, 3.0), (2.0, 3.0)), c=((1.0, 1.0), (0.0, 0.0)))
    assert sw.choice("r1") == "a"  # equidistant, equal ratings
    assert sw.choice("r2") is None  # it can do neither
    assert fixed(((0.0, 3.0), (0.0, 3.0)), c=((0.0, 1.0), (0.0, 0.5))).choice("r1") == "b"


LEAD = """
[mission]
id = "lead"
[arena]
size = [20, 10]
[robot_types.a]
capabilities = {x = 0.8}
[robot_types.b]
capabilities = {y = 1.0}
[[fleet.robots]]
id = "r1"
type = "a"
pose = [1, 1, 0]
[[fleet.robots]]
id = "r2"
type = "a"
pose = [9, 5, 0]
[[fleet.robots]]
id = "r3"
type = "b"
pose = [10, 5, 0]
[[tasks]]
id = "t1"
type = "dwell"
reqcap = ["x"]
reqno = 2
location = [10, 6]
duration = 3
"""


def auctions_at_start(mission, robot: str) -> list[str]:
    """The tasks `robot` calls for bids on at its first decision (it leads them)."""
    core, actions = started_core(mission, robot, "pso")
    return [b.task for b in bodies(actions, Auction)]


def test_of_the_robots_choosing_a_task_the_cheapest_leads_and_the_others_wait():
    m = loads_mission(LEAD)
    # r2 is nearer (Table I cost), so it leads although r1 has the lower id
    assert auctions_at_start(m, "r2") == ["t1"]
    assert auctions_at_start(m, "r1") == []
    core, _ = started_core(m, "r1", "pso")
    assert core.strategy.select(0.0) == Selection("t1", lead=False)  # it waits for r2's call
    core, _ = started_core(m, "r3", "pso")
    assert core.strategy.select(0.0) is None  # it fills no role of t1


def test_equal_costs_go_to_the_lower_robot_id():
    m = loads_mission(LEAD.replace("pose = [1, 1, 0]", "pose = [11, 5, 0]"))
    assert auctions_at_start(m, "r1") == ["t1"]
    assert auctions_at_start(m, "r2") == []


def test_a_robot_bids_its_table_i_cost_and_refuses_what_it_cannot_do():
    m = loads_mission(LEAD)
    r = simulate(m, SimOptions(strategy="pso", seed=1, config=QUIET, max_time=500.0))
    assert r.achieved and check(r.events, m) == []
    award = next(e for e in r.events if e["kind"] == "award")
    assert set(award["roles"]) == {"r1", "r2"}  # r3 has no x: it never fills the role


# ---------------------------------------------------------- a survey-like mission, §3
def survey_mission(robots: int = 20, seed: int = 11):
    """§3: robots of three capability groups (high, medium, low), placed at random in a
    warehouse, and a task of five subtasks at five places, each needing several robots."""
    rng = random.Random(seed)
    groups = {"high": 0.9, "medium": 0.55, "low": 0.2}
    text = ['[mission]\nid = "survey"\n[arena]\nsize = [30, 30]\n']
    for g, c in groups.items():
        text.append(f"[robot_types.{g}]\ncapabilities = {{move = {c}}}\n")
    for i in range(1, robots + 1):
        text.append(f'[[fleet.robots]]\nid = "r{i}"\ntype = "{list(groups)[i % 3]}"\n'
                    f"pose = [{rng.uniform(0, 30):.2f}, {rng.uniform(0, 30):.2f}, 0]\n")
    for s in range(1, 6):
        text.append(f'[[tasks]]\nid = "t{s}"\ntype = "dwell"\nreqcap = ["move"]\nreqno = 3\n'
                    f"location = [{rng.uniform(2, 28):.2f}, {rng.uniform(2, 28):.2f}]\n"
                    "duration = 5\n")
    return loads_mission("".join(text))


def swarm_of(mission, options: PsoOptions | None = None):
    core, _ = started_core(mission, "r1", "pso", options=options)
    return core.strategy, core.strategy.swarm(core.strategy.swarm_input())


def test_the_global_best_pulls_the_swarm_together():
    """§3.3 observed the swarm allocating all robots to the first subtask: here the particles
    end nearer g than they started, and most robots choose one task."""
    strat, sw = swarm_of(survey_mission())
    before = sum(distance(x, sw.g) for x in sw.inp.starts) / len(sw.inp.starts)
    after = sum(distance(x, sw.g) for x in sw.positions) / len(sw.positions)
    choices = [sw.choice(r) for r in sw.inp.robots]
    top = max(set(choices), key=choices.count)
    print(f"mean distance to g: {before:.2f} m at the start, {after:.2f} m after "
          f"{strat.options.iterations} iterations; {choices.count(top)} of {len(choices)} "
          f"robots choose {top}: {sorted((t, choices.count(t)) for t in set(choices))}")
    assert after < before / 2
    assert all(s >= score(sw.inp, j, x, 0.5)
               for j, (s, x) in enumerate(zip(sw.best_score, sw.inp.starts)))


def test_the_swarm_is_the_same_for_a_seed_and_another_for_another_seed():
    m = survey_mission()
    first = swarm_of(m)[1]
    assert swarm_of(m)[1] == first  # every robot with these beliefs computes this swarm
    peer = started_core(m, "r7", "pso")[0].strategy
    assert peer.swarm(peer.swarm_input()) == first
    picks = lambda sw: [sw.choice(r) for r in sw.inp.robots]  # noqa: E731
    others = [picks(swarm_of(m, PsoOptions(seed=s))[1]) for s in range(1, 6)]
    assert any(p != picks(first) for p in others)


def test_a_survey_mission_is_achieved_the_same_way_for_a_seed():
    m = survey_mission()
    runs = [simulate(m, SimOptions(strategy="pso", seed=2, config=QUIET, max_time=2000.0))
            for _ in range(2)]
    assert runs[0].achieved and check(runs[0].events, m) == []
    assert runs[0].makespan == runs[1].makespan


def test_the_memo_is_bounded_and_answers_repeated_inputs():
    strat, sw = swarm_of(survey_mission())
    runs = strat.runs
    assert strat.swarm(strat.swarm_input()) is sw and strat.runs == runs
    # another core of the same process (another instance) finds the swarm computed already
    peer = pso.Pso(strat.view, strat.options)
    assert peer.swarm(peer.swarm_input()) is sw and peer.runs == 0
    for k in range(pso.MEMO_SIZE + 5):
        strat.swarm(SwarmInput(**{**HAND.__dict__, "starts": ((k, 0.0), (4.0, 0.0))}))
    assert len(pso.MEMO) == pso.MEMO_SIZE
    assert strat.runs == runs + pso.MEMO_SIZE + 5

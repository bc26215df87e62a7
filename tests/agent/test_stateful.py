"""A hypothesis state machine drives a simulated team: steps in time, deaths at arbitrary
moments, over a network that delays, duplicates and reorders; after every step the safety
invariants hold on the event log so far, and at the end every invariant holds."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from agent.strategies import BUILTIN
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from agent.strategies.dptss import DptssOptions
from agent.strategy import CoreConfig
from missions.generate import random_mission
from monitor.invariants import check
from muster.planned_schedule import with_schedule
from muster.sim.engine import SimOptions, Simulation

_SCHEDULES = tempfile.TemporaryDirectory(prefix="muster-stateful-")
CFG = CoreConfig(status_period=0.0, status_on_change=False)
FEW_PASSES = DptssOptions(initial_passes=20, repair_passes=4)
SAFETY = ("achieved-once", "achieved-kept", "single-coalition")
PLANNED_EXEMPT = ("freed-reassigned", "feasible-achieved")


class Team(RuleBasedStateMachine):
    sim: Simulation

    @initialize(seed=st.integers(0, 5000), tasks=st.integers(3, 8), robots=st.integers(3, 6),
                strategy=st.sampled_from(list(BUILTIN)),
                latency=st.sampled_from([0.0, 0.01, 0.05]),
                dup=st.sampled_from([0.0, 0.1]), reorder=st.sampled_from([0.0, 0.1]))
    def setup(self, seed, tasks, robots, strategy, latency, dup, reorder):
        self.mission = random_mission(tasks, robots, seed=seed)
        options = FEW_PASSES if strategy == "dptss" else None
        if strategy == "planned":  # (its schedule solved first, as muster sim does)
            options = with_schedule(strategy, None, self.mission,
                                    Path(_SCHEDULES.name) / f"{seed}-{tasks}-{robots}.json", 5.0)
        self.sim = Simulation(self.mission, SimOptions(
            strategy=strategy, strategy_options=options,
            seed=seed, latency=(0.0, latency), duplicate=dup,
            reorder=reorder, max_time=3000.0, config=CFG))
        self.sim.start()
        self.done = False

    @rule(n=st.integers(1, 40))
    def advance(self, n):
        for _ in range(n if not self.done else 0):
            if not self.sim.step():
                self.done = True
                break

    @precondition(lambda self: not self.done and len(self.sim.cores) > 1)
    @rule(data=st.data())
    def kill(self, data):
        robot = data.draw(st.sampled_from(sorted(self.sim.cores)))
        self.sim.kill_now(robot)

    @invariant()
    def safe_so_far(self):
        if hasattr(self, "sim"):
            bad = [v for v in check(self.sim.log.events) if v.invariant in SAFETY]
            assert bad == []

    def teardown(self):
        if not hasattr(self, "sim"):
            return
        while self.sim.step():
            pass
        result = self.sim.finish()
        bad = check(result.events, self.mission)
        if self.sim.o.strategy == "planned":
            # planned re-plans nothing by design: a task a death freed stays undone (the two
            # liveness invariants that say otherwise do not apply), and the run says why
            bad = [v for v in bad if v.invariant not in PLANNED_EXEMPT]
            if not result.achieved:
                assert "planned robot" in result.reason and result.killed, result.reason
        assert bad == []
        if not result.killed:
            assert result.achieved


TestTeam = Team.TestCase
TestTeam.settings = settings(max_examples=200, stateful_step_count=20, deadline=None,
                             derandomize=True, suppress_health_check=[HealthCheck.too_slow])


# Cases the machine found (each was a real bug), replayed as plain tests:
#   a member "recruited" itself into its own short coalition, forever (livelock);
#   an award from a robot that died before it arrived made a memberless coalition hold a task;
#   an auctioneer that awarded others stayed leader, so nobody recruited after a late death;
#   a recruit award that overtook the original one (reordering) looked like a second coalition.
FOUND = [
    ((0, 3, 4, "dptss", 0.0, 0.0, 0.0), [("advance", 24), ("kill", "r4")]),
    ((176, 3, 4, "dptss", 0.01, 0.0, 0.0), [("kill", "r4"), ("advance", 16), ("kill", "r1"),
                                            ("kill", "r2")]),
    ((22, 4, 5, "greedy", 0.01, 0.0, 0.0), [("kill", "r1"), ("advance", 11), ("kill", "r3")]),
    ((104, 5, 6, "dptss", 0.0, 0.0, 0.1), [("kill", "r1"), ("advance", 33)]),
]


@pytest.mark.parametrize("setup, steps", FOUND)
def test_cases_the_machine_found(setup, steps):
    team = Team()
    team.setup(*setup)
    for rule, arg in steps:
        if rule == "advance":
            team.advance(arg)
        else:
            team.sim.kill_now(arg)
        team.safe_so_far()
    team.teardown()

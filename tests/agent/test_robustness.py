"""Random interleavings: message delays, duplicates, reordering and robot deaths in the
in-memory bus, on random missions. Whatever happens, the run invariants hold (the invariant
checker also demands that a mission the survivors can achieve is achieved)."""

from __future__ import annotations

import pytest
from agent.strategies import BUILTIN
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agent.strategies.dptss import DptssOptions
from agent.strategy import CoreConfig
from missions.generate import random_mission
from missions.psplib import DATA_DIR, parse_sm, to_mission
from monitor.invariants import check
from muster.sim.engine import SimOptions, simulate

J30 = DATA_DIR / "j30"
# The derandomized campaign draws the strategies it was built with (its 20 scenarios stay the
# same as strategies are added); every other built-in strategy gets its own smaller campaign
# below, on random missions of up to 7 robots (cbba's bundles on 41-robot PSPLIB instances
# under duplicates and reordering took minutes per scenario).
BASE = ("dptss", "greedy")
# planned is left out: it follows a solver's schedule given to it (tests/agent/
# test_planned_strategy.py) and by design does not recover from a kill, which this campaign
# requires of every strategy whose survivors could achieve the mission
OTHERS = tuple(n for n in BUILTIN if n not in BASE and n != "planned")

CFG = CoreConfig(status_period=0.0, status_on_change=False)
FEW_PASSES = DptssOptions(initial_passes=30, repair_passes=4)


@st.composite
def scenarios(draw):
    kind = draw(st.sampled_from(["random", "psplib"]))
    seed = draw(st.integers(0, 10_000))
    if kind == "random":
        mission = random_mission(draw(st.integers(3, 10)), draw(st.integers(3, 7)), seed=seed)
    else:
        inst = draw(st.sampled_from(["j301_1", "j301_2", "j305_3", "j3011_7", "j3020_4"]))
        mission = to_mission(parse_sm(J30 / f"{inst}.sm"))
    robots = [r.id for r in mission.robots]
    kills = draw(st.lists(st.tuples(st.sampled_from(robots), st.floats(0.0, 30.0)),
                          max_size=2, unique_by=lambda k: k[0]))
    strategy = draw(st.sampled_from(list(BASE)))
    opts = SimOptions(
        strategy=strategy, strategy_options=FEW_PASSES if strategy == "dptss" else None,
        seed=seed,
        latency=(0.0, draw(st.sampled_from([0.0, 0.005, 0.05]))),
        duplicate=draw(st.sampled_from([0.0, 0.05])),
        reorder=draw(st.sampled_from([0.0, 0.05])),
        duration_noise=draw(st.sampled_from([0.0, 0.3])),
        kills=tuple(kills), max_time=3000.0, config=CFG)
    return mission, opts


# Derandomized: the same 20 scenarios every run (a wider random search lives in the
# robustness campaign of the closing notes); shrinking still pinpoints any failure.
@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios())
def test_invariants_hold_under_random_interleavings_and_deaths(sc):
    mission, opts = sc
    result = simulate(mission, opts)
    what = (f"{mission.id} strategy={opts.strategy} seed={opts.seed} latency={opts.latency} "
            f"dup={opts.duplicate} reorder={opts.reorder} noise={opts.duration_noise} "
            f"kills={opts.kills}")
    assert check(result.events, mission) == [], what
    if not opts.kills:
        assert result.achieved, what


@st.composite
def small_scenarios(draw, strategy: str):
    seed = draw(st.integers(0, 10_000))
    mission = random_mission(draw(st.integers(3, 8)), draw(st.integers(3, 6)), seed=seed)
    robots = [r.id for r in mission.robots]
    kills = draw(st.lists(st.tuples(st.sampled_from(robots), st.floats(0.0, 30.0)),
                          max_size=1, unique_by=lambda k: k[0]))
    return mission, SimOptions(
        strategy=strategy, seed=seed,
        latency=(0.0, draw(st.sampled_from([0.0, 0.005, 0.05]))),
        duplicate=draw(st.sampled_from([0.0, 0.05])),
        reorder=draw(st.sampled_from([0.0, 0.05])),
        duration_noise=draw(st.sampled_from([0.0, 0.3])),
        kills=tuple(kills), max_time=3000.0, config=CFG)


@pytest.mark.parametrize("strategy", OTHERS)
@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_other_strategy_keeps_the_invariants_under_interleavings_and_deaths(strategy,
                                                                                  data):
    mission, opts = data.draw(small_scenarios(strategy))
    result = simulate(mission, opts)
    what = (f"{mission.id} strategy={opts.strategy} seed={opts.seed} latency={opts.latency} "
            f"dup={opts.duplicate} reorder={opts.reorder} noise={opts.duration_noise} "
            f"kills={opts.kills}")
    assert check(result.events, mission) == [], what
    if not opts.kills:
        assert result.achieved, what

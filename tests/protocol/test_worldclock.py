"""The world-clock estimate both sides share (protocol.worldclock), at each side's cap: the
agent's in sim seconds (agent.clock), the monitor's in wall seconds (monitor.state)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agent.clock import MAX_EXTRAPOLATION as AGENT_CAP
from agent.clock import WorldClock as AgentClock
from monitor.state import MAX_EXTRAPOLATION as MONITOR_CAP
from protocol.worldclock import WorldClock


def agent() -> WorldClock:
    return WorldClock(max_sim_ahead=AGENT_CAP)


def monitor() -> WorldClock:
    return WorldClock(max_wall_ahead=MONITOR_CAP)


def test_each_side_keeps_its_own_cap() -> None:
    assert (AGENT_CAP, MONITOR_CAP) == (1.0, 2.0)
    assert AgentClock().max_sim_ahead == AGENT_CAP and AgentClock().max_wall_ahead == math.inf


@pytest.mark.parametrize("make", [agent, monitor])
def test_before_any_sample_the_clock_reads_zero_and_does_not_run(make) -> None:
    c = make()
    assert not c.known and c.now(50.0) == 0.0 and c.wall_until(1.0, 50.0) == math.inf


@pytest.mark.parametrize("make", [agent, monitor])
def test_between_samples_it_runs_at_the_world_speed(make) -> None:
    c = make()
    c.observe(10.0, 2.0, wall=100.0)
    assert c.known and c.speed == 2.0 and c.now(100.25) == 10.5
    assert c.now(100.1) == 10.5  # never back
    assert c.wall_until(10.9, 100.25) == pytest.approx(0.2)


def test_the_agents_cap_is_sim_seconds_whatever_the_speed() -> None:
    c = agent()
    c.observe(5.0, 10.0, wall=0.0)
    assert c.now(0.05) == pytest.approx(5.5)
    assert c.now(60.0) == 5.0 + AGENT_CAP  # 0.1 wall s at x10


def test_the_monitors_cap_is_wall_seconds_times_the_speed() -> None:
    c = monitor()
    c.observe(5.0, 5.0, wall=0.0)
    assert c.now(1.5) == 12.5  # past the agent's cap: world/state comes every 0.5 sim s at x5
    assert c.now(60.0) == 5.0 + MONITOR_CAP * 5.0


@pytest.mark.parametrize("make", [agent, monitor])
def test_an_older_sample_is_ignored(make) -> None:
    c = make()
    c.observe(10.0, 1.0, wall=0.0)
    c.observe(9.0, 3.0, wall=0.5)  # overtaken on its way
    assert c.speed == 1.0 and c.now(0.75) == 10.75


@given(st.sampled_from([agent, monitor]),
       st.lists(st.tuples(st.floats(0, 1e4), st.floats(0, 50), st.floats(0, 1e3),
                          st.floats(0, 1e3)), max_size=40))
def test_the_clock_never_goes_back(make, samples) -> None:
    c = make()
    last = 0.0
    for sim_time, speed, wall_seen, wall_asked in samples:
        c.observe(sim_time, speed, wall_seen)
        now = c.now(wall_asked)
        assert now >= last
        last = now

"""monitor.summary: one summary from an event log, equal to what muster sim reports."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.strategy import CoreConfig
from missions.loader import load_mission
from missions.psplib import parse_sm, to_mission
from monitor.events import EventLog, read_events
from monitor.summary import SUMMARY_KEYS, summarize
from muster.sim.engine import SimOptions, Simulation

ROOT = Path(__file__).resolve().parents[2]
J30 = ROOT.parent / "shared/bench/psplib/j30"


def _sim(mission, opts, path=None):
    sim = Simulation(mission, opts, event_log=path)
    return sim, sim.run()


@pytest.mark.parametrize("case", ["smoke", "j301_1-kills"])
def test_summary_of_a_sim_log_equals_the_sim_result(case, tmp_path):
    if case == "smoke":
        m, opts = load_mission(ROOT / "missions/smoke.toml"), SimOptions()
    else:
        m = to_mission(parse_sm(J30 / "j301_1.sm"))
        opts = SimOptions(kills=(("r1", 5.0), ("r20", 12.0)), config=CoreConfig(status_period=0))
    sim, r = _sim(m, opts, tmp_path / "events.jsonl")
    s = summarize(read_events(tmp_path / "events.jsonl"), m)
    assert tuple(s) == SUMMARY_KEYS
    expected = r.summary()
    for key in SUMMARY_KEYS:
        if key != "wall_seconds":  # the engine's own measure; a sim log has no wall stamps
            assert s[key] == expected[key], key
    assert s["wall_seconds"] == 0.0
    # Independent of the summary: the world's achievement times and the kills asked for.
    ends = {t["id"]: t["end"] for t in s["tasks"]}
    assert ends == {tid: round(at, 6) for tid, at in sim._achieved_at.items()}
    assert s["achieved"] and s["makespan"] == pytest.approx(max(sim._achieved_at.values()))
    assert [k["robot"] for k in s["killed"]] == [r for r, _ in opts.kills]
    assert s["messages_total"] == sum(s["messages"].values()) > 0


def test_summary_without_run_end_and_with_wall_stamps():
    m = load_mission(ROOT / "missions/smoke.toml")
    walls = iter([100.0, 101.0, 103.5, 104.25, 110.0])
    log = EventLog(clock=lambda: next(walls))
    log.add(0, "run_start", mission="smoke", strategy="", robots=["r1", "r2", "r3"], seed=3)
    log.add(1, "task_started", task="look", auction_id="a1", robots=["r3"])
    log.add(4, "task_achieved", task="look", robots=["r3"])
    log.add(5, "messages", counts={"bid": 2, "award": 1}, by_task={}, rejected={})
    log.add(6, "robot_killed", robot="r2")
    s = summarize(log.events, m)
    assert s["wall_seconds"] == 10.0 and s["seed"] == 3 and s["robots"] == 3
    assert not s["achieved"] and s["makespan"] == 4.0
    assert s["messages"] == {"award": 1, "bid": 2} and s["messages_total"] == 3
    look = next(t for t in s["tasks"] if t["id"] == "look")
    assert look == {"id": "look", "state": "achieved", "start": 1.0, "end": 4.0,
                    "coalition": ["r3"]}
    assert s["killed"] == [{"robot": "r2", "at": 6.0}]

"""`muster sim` with optional tasks: a run ends achieved without an optional task whose window
has passed, and no robot starts an optional task it cannot finish inside its window."""

from __future__ import annotations

import pytest

from agent.strategies import names
from missions.loader import loads_mission
from muster.sim.engine import SimOptions, simulate

MISSION = """
[mission]
id = "late"
[arena]
size = [20, 20]
[robot_types.bot]
capabilities = {work = 1.0}
[fleet]
bot = 1
[[tasks]]
id = "must"
type = "dwell"
reqcap = ["work"]
location = [2, 2]
duration = 20
[[tasks]]
id = "early"
type = "dwell"
reqcap = ["work"]
location = [2, 3]
duration = 5
optional = true
value = 1
window = [0, 12]
deps = ["must"]
[[tasks]]
id = "bonus"
type = "dwell"
reqcap = ["work"]
location = [3, 3]
duration = 2
optional = true
value = 1
"""


@pytest.mark.parametrize("strategy", ["dptss", "greedy"])
def test_an_expired_optional_task_is_skipped_and_the_run_is_achieved(strategy: str) -> None:
    assert strategy in names()
    res = simulate(loads_mission(MISSION), SimOptions(strategy=strategy, max_time=1e4))
    state = {t["id"]: t["state"] for t in res.tasks}
    assert res.achieved
    assert state["must"] == "achieved" and state["bonus"] == "achieved"
    assert state["early"] == "not achieved"  # (must ends at >= 20, past early's window)
    assert all(t["start"] is None for t in res.tasks if t["id"] == "early")

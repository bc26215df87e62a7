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


WINDOWED = """
[mission]
id = "later"
[arena]
size = [20, 20]
[robot_types.bot]
capabilities = {work = 1.0}
[fleet]
bot = 2
[[tasks]]
id = "call"
type = "dwell"
reqcap = ["work"]
location = [2, 2]
duration = 5
window = [25, 100]
[[tasks]]
id = "meet"
type = "dwell"
reqcap = ["work"]
reqno = 2
location = [4, 4]
duration = 5
window = [40, 100]
"""

DECENTRALIZED = [s for s in names() if s != "planned"]  # (planned follows a solved schedule)


@pytest.mark.parametrize("strategy", DECENTRALIZED)
def test_no_task_starts_before_its_window_opens(strategy: str) -> None:
    """The robots get there early and wait: a user is available from the window's start."""
    res = simulate(loads_mission(WINDOWED), SimOptions(strategy=strategy, max_time=1e4))
    start = {t["id"]: t["start"] for t in res.tasks}
    assert res.achieved
    assert start["call"] >= 25.0 - 1e-6 and start["meet"] >= 40.0 - 1e-6


@pytest.mark.parametrize("strategy", DECENTRALIZED)
def test_no_reminder_starts_once_its_game_began(strategy: str) -> None:
    """RETIRE's reminders serve a game: once the game started, one is closed for good, and a
    coalition formed for it withdraws (whatever task lists the strategy keeps)."""
    from missions.retirement import retirement_mission

    m = retirement_mission(1)
    res = simulate(m, SimOptions(strategy=strategy, seed=1))
    start = {t["id"]: t["start"] for t in res.tasks}
    for t in m.tasks:
        if t.window is not None and start[t.id] is not None:
            assert start[t.id] >= t.window[0] - 1e-6, t.id
        if t.serves and start[t.id] is not None and start[t.serves] is not None:
            assert start[t.id] <= start[t.serves] + 1e-6, (t.id, start[t.id], start[t.serves])

"""RETIRE Table 1's scenarios as missions: sizes as the paper's, and scenario 1 solved to the
optimum (every user plays the one game, no recharge) with a schedule the checker accepts."""

from __future__ import annotations

import pytest

from missions.generate import retirement_mission
from muster.schedule_check import check_schedule
from muster.solve_model import solve


@pytest.mark.parametrize("scenario, users, games", [(1, 3, 1), (2, 7, 2), (3, 10, 2)])
def test_sizes_follow_table_1(scenario: int, users: int, games: int) -> None:
    m = retirement_mission(scenario)
    assert sum(t.id.startswith("tele-") for t in m.tasks) == users
    assert sum(t.id.startswith("bingo-") for t in m.tasks) == games
    assert sum(t.value for t in m.tasks) == users * games


def test_scenario_1_is_solved_to_the_optimum() -> None:
    m = retirement_mission(1)
    sol = solve(m, seconds=30, workers=1, objective="value")
    assert (sol.status, sol.value, sol.recharges) == ("optimal", 3.0, 0)
    assert check_schedule(m, sol.schedule) == []

"""`muster solve` with optional valued tasks, parties, `serves` and batteries (issue 15, RETIRE
§3.4): the value objective and the battery model agree with brute force on tiny missions, and the
checker refuses schedules that empty a battery, overlap a party or serve too late."""

from __future__ import annotations

import itertools
from dataclasses import replace

import pytest
from typer.testing import CliRunner

from missions.loader import loads_mission
from missions.model import Mission, distance
from muster import cli
from muster.schedule_check import check_schedule
from muster.solve_model import solve
from test_solve import brute_force  # (tests/muster/test_solve.py: no code shared with the model)

HEAD = """
[mission]
id = "tiny"
[arena]
size = [10, 10]
chargers = [{id = "dock", pos = [5, 5], rate = 5}]
[robot_types.bot]
capabilities = {work = 1.0}
battery = {capacity = CAP, move = 1.0, work = 0.5, charge = 5.0}
"""


def mission(tasks: str, cap: float = 1000.0, robots: str = "[fleet]\nbot = 2\n") -> Mission:
    return loads_mission(HEAD.replace("CAP", repr(cap)) + robots + tasks)


def dwell(tid: str, at: tuple[float, float], dur: float, extra: str = "") -> str:
    return (f'[[tasks]]\nid = "{tid}"\ntype = "dwell"\nreqcap = ["work"]\n'
            f"location = [{at[0]}, {at[1]}]\nduration = {dur}\n{extra}\n")


VALUED = [  # windows that leave room for some of the optional tasks, not all
    dwell("must", (1, 1), 3) + dwell("o1", (8, 8), 4, "optional = true\nvalue = 2\nwindow = [0, 12]")
    + dwell("o2", (2, 8), 4, "optional = true\nvalue = 1\nwindow = [0, 12]")
    + dwell("o3", (8, 2), 6, "optional = true\nvalue = 1\nwindow = [0, 9]"),
    dwell("must", (5, 5), 6) + dwell("o1", (9, 9), 5, "optional = true\nvalue = 1\nwindow = [0, 10]")
    + dwell("o2", (1, 9), 5, "optional = true\nvalue = 1\nwindow = [0, 10]")
    + dwell("o3", (5, 1), 2, "optional = true\nvalue = 3\ndeps = [\"o2\"]"),
]


def best_by_value(m: Mission) -> tuple[float, int]:
    """(value, makespan in ticks) of RETIRE's objective, by brute force over every subset of
    the optional tasks, each subset scheduled by test_solve's exhaustive search."""
    optional = [t for t in m.tasks if t.optional]
    best: tuple[float, int] | None = None
    for k in range(len(optional) + 1):
        for chosen in itertools.combinations(optional, k):
            keep = {t.id for t in m.tasks if not t.optional} | {t.id for t in chosen}
            tasks = tuple(replace(t, optional=False, value=0.0)
                          for t in m.tasks if t.id in keep)
            if any(d not in keep for t in tasks for d in t.deps):
                continue
            made = brute_force(replace(m, tasks=tasks))
            value = sum(t.value for t in chosen)
            if made is not None and (best is None or (value, -made) > (best[0], -best[1])):
                best = (value, made)
    assert best is not None
    return best


@pytest.mark.parametrize("tasks", VALUED)
def test_value_objective_agrees_with_brute_force(tasks: str) -> None:
    m = mission(tasks)
    sol = solve(m, seconds=20, workers=1, objective="value")
    value, made = best_by_value(m)
    assert sol.status == "optimal"
    assert (sol.value, round(sol.makespan * 100)) == (value, made)
    assert check_schedule(m, sol.schedule) == []
    assert value < sum(t.value for t in m.tasks)  # (the windows really leave some out)


def test_makespan_objective_skips_what_is_optional() -> None:
    m = mission(VALUED[0])
    sol = solve(m, seconds=10, workers=1)
    assert [s.task for s in sol.schedule] == ["must"] and sol.value == 0


# --------------------------------------------------------------------------- batteries
ONE = '[[fleet.robots]]\nid = "r1"\ntype = "bot"\npose = [5, 5]\n'
TRIP = (dwell("a", (9, 5), 2) + dwell("b", (1, 5), 2)
        + '[[tasks]]\nid = "charge"\ntype = "recharge"\nreqcap = []\ntarget = "dock"\n'
          "optional = true\n")


def brute_force_battery(m: Mission) -> float | None:
    """The shortest makespan of one robot over every order of every subset of the tasks that
    holds the mandatory ones, replaying its battery (start full; move per metre, work per
    second, a recharge to full at the charger's rate); None when every order runs empty."""
    robot = m.robots[0]
    b = m.robot_type(robot.id).battery
    best = None
    mandatory = [t for t in m.tasks if not t.optional]
    optional = [t for t in m.tasks if t.optional]
    for k in range(len(optional) + 1):
        for extra in itertools.combinations(optional, k):
            for order in itertools.permutations(mandatory + list(extra)):
                now, level, at, ok = 0.0, b.capacity, robot.pose[:2], True
                for t in order:
                    d = distance(at, m.task_start(t))
                    now, level = now + d / m.robot_type(robot.id).speed, level - b.move * d
                    if level < -1e-9:
                        ok = False
                        break
                    if t.type == "recharge":
                        now, level = now + (b.capacity - level) / 5.0, b.capacity
                    else:
                        now, level = now + t.duration, level - b.work * t.duration
                    at = m.task_end(t)
                if ok and level >= -1e-9 and (best is None or now < best):
                    best = now
    return best


@pytest.mark.parametrize("cap, recharges", [(14.5, 0), (12.0, 1), (30.0, 0)])
def test_battery_and_recharge_agree_with_brute_force(cap: float, recharges: int) -> None:
    m = mission(TRIP, cap=cap, robots=ONE)
    sol = solve(m, seconds=20, workers=1)
    assert sol.status == "optimal" and sol.recharges == recharges
    assert sol.makespan == pytest.approx(brute_force_battery(m), abs=0.05)
    assert check_schedule(m, sol.schedule) == []


def test_a_battery_too_small_for_any_order_is_infeasible() -> None:
    m = mission(TRIP, cap=7.0, robots=ONE)
    assert brute_force_battery(m) is None
    assert solve(m, seconds=10, workers=1).status == "infeasible"


def test_checker_refuses_an_empty_battery_and_a_short_recharge() -> None:
    m = mission(TRIP, cap=12.0, robots=ONE)
    good = list(solve(m, seconds=10, workers=1).schedule)
    without = [s for s in good if s.task != "charge"]
    assert any("battery empty" in p for p in check_schedule(m, without))
    short = [replace(s, end=s.start + 0.1) if s.task == "charge" else s for s in good]
    assert any("filling up takes" in p for p in check_schedule(m, short))


# ------------------------------------------------------------------ parties and serves
USER = (dwell("visit", (1, 1), 4, 'parties = ["u1"]')
        + dwell("game", (9, 9), 6, "optional = true")
        + dwell("remind", (1, 1), 1, 'optional = true\nvalue = 1\nserves = "game"\n'
                'parties = ["u1"]'))


def test_a_party_is_in_one_task_at_a_time_and_served_tasks_come_after() -> None:
    m = mission(USER)
    sol = solve(m, seconds=10, workers=1, objective="value")
    assert sol.status == "optimal" and sol.value == 1
    at = {s.task: s for s in sol.schedule}
    assert at["remind"].end <= at["game"].start + 1e-9
    spans = sorted((at[t].start, at[t].end) for t in ("visit", "remind", "game"))
    assert all(a[1] <= b[0] + 1e-9 for a, b in zip(spans, spans[1:]))  # u1 plays the game too
    assert check_schedule(m, sol.schedule) == []
    same = [replace(s, start=at["visit"].start, end=at["visit"].start + 1)
            if s.task == "remind" else s for s in sol.schedule]
    assert any("party u1" in p for p in check_schedule(m, same))
    late = [replace(s, start=at["game"].end, end=at["game"].end + 1)
            if s.task == "remind" else s for s in sol.schedule]
    assert any("serves game" in p for p in check_schedule(m, late))


def test_cli_objective_value_reports_value_and_recharges(tmp_path) -> None:
    f = tmp_path / "u.toml"
    f.write_text(HEAD.replace("CAP", "1000.0") + "[fleet]\nbot = 2\n" + USER)
    done = CliRunner().invoke(cli.build("solve"), ["solve", str(f), "--objective", "value"])
    assert done.exit_code == 0, done.output
    assert "value 1, recharges 0" in done.output

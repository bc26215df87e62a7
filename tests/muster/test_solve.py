"""`muster solve`: CP-SAT's schedules are optimal (against brute force on tiny missions and
PSPLIB's published optima) and valid by muster's own rules (the checker, which must also refuse
broken schedules)."""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from agent.costs import travel_time
from missions.generate import random_mission
from missions.model import Mission
from missions.psplib import load_optimum_table, parse_sm, to_mission
from missions.timing import execution_time
from muster import cli
from muster.schedule_check import check_schedule, fills_roles
from muster.solve_model import SCALE, Scheduled, Unsolvable, solve

ROOT = Path(__file__).resolve().parents[2]
J30 = ROOT / "data" / "psplib" / "j30"


def up(seconds: float) -> int:
    """The solver's rounding (whole ticks, up), written out again so that the brute force
    below shares no code with the model."""
    return max(0, math.ceil(seconds * SCALE - 1e-9))


def coalitions(m: Mission, task) -> list[tuple[str, ...]]:
    ids = [r.id for r in m.robots]
    return [c for c in itertools.combinations(ids, task.reqno) if fills_roles(m, task, c)]


def earliest_makespan(m: Mission, crew: dict, order: dict) -> int | None:
    """Ticks of the earliest schedule with these coalitions and per-robot orders (None when the
    orders and the dependencies wait on each other, or a window is missed)."""
    end: dict[str, int] = {}
    pending = [t for t in m.tasks]
    while pending:
        ready = [t for t in pending if all(d in end for d in t.deps) and all(
            order[r].index(t.id) == 0 or order[r][order[r].index(t.id) - 1] in end
            for r in crew[t.id])]
        if not ready:
            return None
        for t in ready:
            s = max([end[d] for d in t.deps] + [up(t.window[0]) if t.window else 0])
            for r in crew[t.id]:
                rt, i = m.robot_type(r), order[r].index(t.id)
                if i == 0:
                    s = max(s, up(travel_time(m, rt, m.robot_by_id[r].pose[:2],
                                              m.task_start(t))))
                else:
                    prev = m.task_by_id[order[r][i - 1]]
                    s = max(s, end[prev.id] + up(travel_time(m, rt, m.task_end(prev),
                                                             m.task_start(t))))
            slow = min(m.robot_type(r).speed for r in crew[t.id])
            end[t.id] = s + up(execution_time(m, t, slow))
            if t.window and end[t.id] > math.floor(t.window[1] * SCALE + 1e-9):
                return None
            pending.remove(t)
    return max(end.values())


def brute_force(m: Mission) -> int | None:
    """The optimum in ticks over every choice of coalitions and every order per robot."""
    best = None
    for choice in itertools.product(*(coalitions(m, t) for t in m.tasks)):
        crew = {t.id: c for t, c in zip(m.tasks, choice)}
        mine = {r.id: [t.id for t in m.tasks if r.id in crew[t.id]] for r in m.robots}
        for orders in itertools.product(*(itertools.permutations(v) for v in mine.values())):
            made = earliest_makespan(m, crew, dict(zip(mine, orders)))
            if made is not None and (best is None or made < best):
                best = made
    return best


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_optimal_on_tiny_missions_and_equal_to_brute_force(seed: int) -> None:
    m = random_mission(3 + seed % 2, 2 + seed % 2, seed=seed, arena=(10, 10), max_reqno=2)
    sol = solve(m, seconds=10, workers=1)
    assert sol.status == "optimal"
    assert check_schedule(m, sol.schedule) == []
    assert round(sol.makespan * SCALE) == brute_force(m)
    assert sol.bound == sol.makespan


def test_a_window_that_forces_a_late_start_is_kept() -> None:
    m = random_mission(3, 2, seed=7, arena=(10, 10), max_reqno=1)
    late = replace(m.tasks[0], window=(40.0, 1e4))
    m = replace(m, tasks=(late, *m.tasks[1:]))
    sol = solve(m, seconds=10, workers=1)
    assert next(s for s in sol.schedule if s.task == late.id).start >= 40.0
    assert check_schedule(m, sol.schedule) == []
    assert round(sol.makespan * SCALE) == brute_force(m)


@pytest.mark.parametrize("name", ["j301_1", "j301_7", "j302_2"])
def test_psplib_j30_reaches_the_known_optimum(name: str) -> None:
    m = to_mission(parse_sm(J30 / f"{name}.sm"))
    optimum = load_optimum_table(ROOT / "data" / "psplib" / "j30opt.sm")[name]
    sol = solve(m, seconds=20, workers=2)
    assert (sol.status, sol.makespan) == ("optimal", optimum)
    assert check_schedule(m, sol.schedule) == []


def test_checker_refuses_broken_schedules() -> None:
    m = random_mission(4, 3, seed=2, arena=(10, 10), max_reqno=2)
    good = list(solve(m, seconds=10, workers=1).schedule)
    assert check_schedule(m, good) == []
    by_id = {s.task: i for i, s in enumerate(good)}
    dep_task = next(t for t in m.tasks if t.deps)
    i, d = by_id[dep_task.id], good[by_id[dep_task.deps[0]]]
    early = good[:i] + [replace(good[i], start=d.start, end=d.start + good[i].end
                                - good[i].start)] + good[i + 1:]
    assert any("before its dependency" in p for p in check_schedule(m, early))
    short = good[:i] + [replace(good[i], end=good[i].start + 0.001)] + good[i + 1:]
    assert any("lasts" in p for p in check_schedule(m, short))
    assert any("not scheduled" in p for p in check_schedule(m, good[1:]))
    wrong = [replace(s, robots=s.robots[1:]) if len(s.robots) > 1 else s for s in good]
    if wrong != good:
        assert any("do not fill its roles" in p for p in check_schedule(m, wrong))
    # one robot in every task at the same time: overlaps, and no time to drive between them
    solo = m.robots[0].id
    at_once = [replace(s, start=0.0, end=s.end - s.start, robots=(solo,)) for s in good]
    problems = check_schedule(m, at_once)
    assert any("two tasks at once" in p for p in problems)


def test_checker_refuses_a_drive_too_short() -> None:
    m = random_mission(3, 2, seed=4, arena=(10, 10), max_reqno=1)
    sol = solve(m, seconds=10, workers=1)
    first = min(sol.schedule, key=lambda s: s.start)
    moved = [replace(s, start=0.0, end=s.end - s.start) if s is first else s
             for s in sol.schedule]
    drive = travel_time(m, m.robot_type(first.robots[0]), m.robot_by_id[first.robots[0]].pose[:2],
                        m.task_start(m.task_by_id[first.task]))
    assert drive > 0.0
    assert any("cannot drive" in p for p in check_schedule(m, moved))


def test_a_mission_with_a_recharge_is_solved_and_checked() -> None:
    m = random_mission(4, 3, seed=1, kinds=("dwell", "recharge"), arena=(10, 10))
    assert any(t.type == "recharge" for t in m.tasks)
    sol = solve(m, seconds=10, workers=1)
    assert sol.status == "optimal" and check_schedule(m, sol.schedule) == []


def test_idle_drain_is_refused_with_a_reason() -> None:
    m = random_mission(4, 3, seed=1, kinds=("dwell", "recharge"), arena=(10, 10))
    types = {n: replace(rt, battery=replace(rt.battery, idle=0.1))
             for n, rt in m.robot_types.items()}
    with pytest.raises(Unsolvable, match="idle"):
        solve(replace(m, robot_types=types), seconds=1)


def test_idle_drain_without_recharges_leaves_the_batteries_out() -> None:
    """The warehouse's grippers drain idle and no task recharges them: solved as before the
    solver counted energy (bench compare --solve-seconds and planned need it)."""
    from muster import solve_energy

    m = random_mission(4, 3, seed=1, kinds=("dwell",), arena=(10, 10))
    types = {n: replace(rt, battery=replace(rt.battery, idle=0.1, capacity=1.0))
             for n, rt in m.robot_types.items()}
    m = replace(m, robot_types=types)
    assert solve_energy.matters(m) and not solve_energy.modelled(m)
    sol = solve(m, seconds=10, workers=1)
    assert sol.status == "optimal" and check_schedule(m, sol.schedule) == []


# --------------------------------------------------------------------------------- CLI
def _run(*args: str):
    return CliRunner().invoke(cli.build("solve"), ["solve", *args])


def test_cli_prints_the_table_and_writes_the_json(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    done = _run(str(ROOT / "missions" / "smoke.toml"), "--seconds", "10", "--json", str(out))
    assert done.exit_code == 0, done.output
    assert "status optimal" in done.output and "push-box" in done.output
    report = json.loads(out.read_text())
    assert {"makespan", "status", "bound", "wall_seconds", "schedule"} <= set(report)
    assert {"task", "start", "end", "robots"} == set(report["schedule"][0])
    from missions.loader import load_mission

    sched = [Scheduled(s["task"], s["start"], s["end"], tuple(s["robots"]))
             for s in report["schedule"]]
    assert check_schedule(load_mission(ROOT / "missions" / "smoke.toml"), sched) == []


@pytest.mark.parametrize("args, said", [
    (["nope.toml"], "nope.toml: no such file"),
    ([str(ROOT / "missions" / "smoke.toml"), "--seconds", "0"], "--seconds 0"),
    ([str(ROOT / "missions" / "smoke.toml"), "--workers", "0"], "--workers 0"),
    ([str(ROOT / "missions" / "smoke.toml"), "--objective", "speed"], "--objective speed"),
])
def test_cli_bad_input_exits_2_with_one_line(args: list[str], said: str) -> None:
    done = _run(*args)
    assert done.exit_code == 2
    assert said in done.output and "Traceback" not in done.output


def test_cli_without_ortools_says_how_to_install_it(monkeypatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "ortools" else real(name, *a))
    done = _run(str(ROOT / "missions" / "smoke.toml"))
    assert done.exit_code == 2 and "pip install" in done.output


def test_cli_infeasible_window_exits_1(tmp_path: Path) -> None:
    text = (ROOT / "missions" / "smoke.toml").read_text().replace(
        'id = "meet"', 'id = "meet"\nwindow = [0, 5]')
    f = tmp_path / "tight.toml"
    f.write_text(text)
    done = _run(str(f), "--seconds", "5")
    assert done.exit_code == 1 and "infeasible" in done.output



def test_the_json_is_written_even_when_stdout_is_closed_early(tmp_path: Path) -> None:
    """`muster solve M --json F | head -1`: the reader goes away after the first line; the
    file must be there all the same (it is written before the table is printed)."""
    import subprocess
    import sys

    out = tmp_path / "s.json"
    proc = subprocess.Popen([sys.executable, "-m", "muster", "solve",
                             str(ROOT / "missions" / "smoke.toml"), "--json", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=ROOT)
    assert proc.stdout is not None
    proc.stdout.close()  # (nobody reads: printing fails with a broken pipe)
    proc.wait(timeout=120)
    assert json.loads(out.read_text())["status"] == "optimal"

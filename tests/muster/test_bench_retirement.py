"""`muster bench retirement` at a small size (scenario 1, dptss and greedy): the report's keys,
the solver's optimal participation at least every strategy's, the PNG; a run scored as the
paper scores it (a game counts a reminded user only when they were free for it); bad flags
refused in one line (exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missions.retirement import retirement_mission
from muster import cli
from muster.bench_retirement_metrics import run_metrics


def test_bench_retirement_scenario_1_solver_beats_the_strategies(tmp_path):
    out = tmp_path / "r.json"
    res = CliRunner().invoke(cli.app, ["bench", "retirement", "--scenarios", "1", "--seconds",
                                       "10", "--strategies", "dptss,greedy", "--json", str(out)])
    assert res.exit_code == 0, res.output
    report = json.loads(out.read_text())
    (row,) = report["results"]
    assert {"scenario", "users", "robots", "regions", "solve_status", "solve_seconds",
            "participation", "recharges", "strategies"} <= set(row)
    assert (row["scenario"], row["users"], row["robots"], row["regions"]) == (1, 3, 2, 8)
    assert row["solve_status"] == "optimal"
    assert set(row["strategies"]) == {"dptss", "greedy"}
    for got in row["strategies"].values():
        assert {"participation", "recharges", "achieved"} <= set(got)
        assert row["participation"] >= got["participation"]
    assert Path(report["plot"]).is_file()


def _row(task, start, end):
    return {"id": task, "state": "achieved", "start": start, "end": end, "coalition": ["r1"]}


def test_a_reminded_user_busy_during_the_game_does_not_count():
    m = retirement_mission(1)
    base = [_row("bingo-1", 100.0, 160.0), _row("remind-u1-g1", 10.0, 12.0),
            _row("remind-u2-g1", 20.0, 22.0), _row("recharge-1", 30.0, 40.0),
            _row("remind-u3-g1", 170.0, 172.0)]  # (after the game: reminds nobody)
    free = run_metrics(m, base + [_row("tele-u1", 200.0, 230.0)])
    assert free == {"participation": 2.0, "recharges": 1, "achieved": False}
    busy = run_metrics(m, base + [_row("tele-u1", 120.0, 150.0)])  # (u1 in telepresence)
    assert busy["participation"] == 1.0


@pytest.mark.parametrize("args, said", [
    (["--scenarios", "4"], "4 is not a scenario of RETIRE Table 1"),
    (["--strategies", "dptss,nope"], "unknown strategy 'nope'"),
    (["--strategies", "planned"], "planned follows muster solve's schedule"),
    (["--seconds", "0"], "--seconds 0: expected a positive time limit"),
    (["--jobs", "0"], "--jobs 0"),
])
def test_bad_flags_are_refused_in_one_line(args, said):
    res = CliRunner().invoke(cli.app, ["bench", "retirement", *args])
    assert res.exit_code == 2, res.output
    assert said in res.output and "Traceback" not in res.output

"""`muster bench noise` at a small size: planned solved once per mission and run beside the
others at every level, the report's keys, the PNG, the verdict computed from the results, and
bad flags refused in one line (exit 2); the kinematic world's travel noise changes drives."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missions.loader import load_mission
from muster import cli
from muster.bench_noise import verdict
from muster.sim.engine import SimOptions, simulate

ROOT = Path(__file__).resolve().parents[2]
SMOKE = str(ROOT / "missions" / "smoke.toml")


def test_bench_noise_reports_every_strategy_at_every_level(tmp_path):
    out = tmp_path / "noise.json"
    res = CliRunner().invoke(cli.app, ["bench", "noise", "--mission", SMOKE, "--noise", "0,0.3",
                                       "--runs", "2", "--strategies", "greedy,planned",
                                       "--solve-seconds", "10", "--json", str(out)])
    assert res.exit_code == 0, res.output
    report = json.loads(out.read_text())
    got = {(r["strategy"], r["noise"]): r for r in report["results"]}
    assert set(got) == {(s, x) for s in ("greedy", "planned") for x in (0.0, 0.3)}
    for r in got.values():
        assert r["runs"] == 2 and set(r["makespan"]) == {"mean", "stdev"}
    assert got[("planned", 0.0)]["achieved"] == 1.0
    assert got[("planned", 0.0)]["makespan"]["stdev"] == 0.0  # (no noise: the same run)
    assert Path(report["plot"]).is_file() and Path(report["schedules"]["smoke"]).is_file()
    assert report["verdict"] in res.output and "planned at noise 0.3" in report["verdict"]


def test_the_verdict_follows_the_numbers():
    def row(s, x, m):
        return {"strategy": s, "noise": x, "makespan": {"mean": m, "stdev": 0.0}}
    wins = verdict([row("dptss", 0.0, 110), row("dptss", 0.5, 120),
                    row("planned", 0.0, 100), row("planned", 0.5, 130)])
    assert wins.startswith("dptss beats planned at noise 0.5") and "gains on planned" in wins
    loses = verdict([row("dptss", 0.0, 110), row("dptss", 0.5, 150),
                     row("planned", 0.0, 100), row("planned", 0.5, 120)])
    assert loses.startswith("dptss does not beat planned") and "loses ground to planned" in loses


def test_travel_noise_changes_the_drives_and_keeps_a_seed_deterministic():
    m = load_mission(SMOKE)
    base = simulate(m, SimOptions(strategy="greedy"))
    noisy = [simulate(m, SimOptions(strategy="greedy", travel_noise=0.5, seed=3))
             for _ in range(2)]
    assert noisy[0].makespan == noisy[1].makespan != base.makespan


@pytest.mark.parametrize("args, said", [
    (["--noise", "0.1,x"], "--noise '0.1,x'"),
    (["--noise", "1.5"], "1.5 is not in [0, 1)"),
    (["--runs", "0"], "--runs 0"),
    (["--strategies", "nope"], "unknown strategy 'nope'"),
    (["--solve-seconds", "0"], "--solve-seconds 0"),
])
def test_bad_flags_exit_2_in_one_line(args, said):
    res = CliRunner().invoke(cli.app, ["bench", "noise", "--mission", SMOKE, *args])
    assert res.exit_code == 2, res.output
    assert said in res.output and "Traceback" not in res.output


def test_bench_quality_solves_each_instance_for_planned(tmp_path):
    """planned under bench quality follows each PSPLIB instance's own schedule: the
    published optimum, as muster solve reaches it."""
    out = tmp_path / "q.json"
    res = CliRunner().invoke(cli.app, ["bench", "quality", "--suite", "j30", "--limit", "2",
                                       "--strategy", "planned", "--json", str(out)])
    assert res.exit_code == 0, res.output
    rows = json.loads(out.read_text())["results"]
    assert len(rows) == 2 and all(r["achieved"] and r["deviation_pct"] == 0 for r in rows)


@pytest.mark.parametrize("bench", [["core", "--robots", "10"], ["team-size"]])
def test_benches_that_make_a_mission_per_run_refuse_planned_in_one_line(bench):
    res = CliRunner().invoke(cli.app, ["bench", *bench, "--strategy" if bench[0] == "core"
                                       else "--strategies", "planned"])
    assert res.exit_code == 2, res.output
    assert "makes a new mission per run" in res.output and "Traceback" not in res.output

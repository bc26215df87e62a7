"""`muster bench compare`: every strategy asked runs the same missions and seeds, the report
aggregates them per strategy (with the gap to PSPLIB's optimum where one is known), a PNG is
drawn beside the JSON, and bad input is refused with exit code 2 before anything runs."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missions.psplib import DATA_DIR
from muster.cli import app

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "missions" / "smoke.toml"
KEYS = {"strategy", "runs", "achieved", "makespan", "gap_pct", "path_length",
        "messages_total", "wall_seconds", "strategy_options"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    """Two j30 instances in a directory named j30, PSPLIB's optimum table beside it."""
    d = tmp_path / "j30"
    d.mkdir()
    for name in ("j301_1", "j301_2"):
        shutil.copy(DATA_DIR / "j30" / f"{name}.sm", d)
    shutil.copy(DATA_DIR / "j30opt.sm", tmp_path / "j30opt.sm")
    return d


def compare(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(app, ["bench", "compare", *args])
    return res.exit_code, res.output


def test_two_strategies_on_one_mission_with_two_seeds(tmp_path):
    out = tmp_path / "c.json"
    code, text = compare("--mission", str(SMOKE), "--strategies", "dptss,greedy", "--runs",
                         "2", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert Path(rep["mission"]) == SMOKE and rep["seed"] == 0
    assert [r["strategy"] for r in rep["results"]] == ["dptss", "greedy"]
    for r in rep["results"]:
        assert set(r) == KEYS
        assert r["runs"] == 2 and r["achieved"] == 1.0 and r["makespan"] > 0
        assert r["gap_pct"] is None  # (a TOML mission: no optimum known)
        assert r["path_length"] > 0 and r["messages_total"] > 0 and r["wall_seconds"] > 0
    assert sorted((r["strategy"], r["seed"]) for r in rep["per_run"]) == [
        ("dptss", 0), ("dptss", 1), ("greedy", 0), ("greedy", 1)]
    png = out.with_suffix(".png")  # the plot goes beside the JSON
    assert rep["plot"] == str(png) and png.read_bytes()[:8] == PNG_MAGIC
    assert "greedy" in text and "makespan" in text and "4/4" in text  # table and progress


def test_a_psplib_suite_reports_the_gap_to_the_optimum_table_beside_it(suite, tmp_path):
    out = tmp_path / "s.json"
    plot = tmp_path / "plots" / "gap.png"
    code, text = compare("--suite", str(suite), "--strategies", "dptss,greedy", "--json",
                         str(out), "--plot", str(plot))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert rep["instances"] == ["j301_1", "j301_2"] and rep["runs_per_instance"] == 1
    optimum = {"j301_1": 43, "j301_2": 47}  # from j30opt.sm
    for row in rep["per_run"]:
        assert row["optimum"] == optimum[row["instance"]]
        assert row["deviation_pct"] == pytest.approx(
            (row["makespan"] / row["optimum"] - 1) * 100, abs=1e-3)
    by = {r["strategy"]: r for r in rep["results"]}
    for name, r in by.items():
        devs = [x["deviation_pct"] for x in rep["per_run"] if x["strategy"] == name]
        assert r["runs"] == 2 and r["gap_pct"] == pytest.approx(sum(devs) / 2, abs=1e-3)
    assert isinstance(by["dptss"]["gap_pct"], float) and by["dptss"]["gap_pct"] >= 0
    assert by["dptss"]["path_length"] == 0  # (PSPLIB missions have no travel)
    assert plot.read_bytes()[:8] == PNG_MAGIC and not out.with_suffix(".png").exists()


def test_a_suite_of_toml_missions_taken_in_natural_order_up_to_the_limit(tmp_path):
    d = tmp_path / "mine"
    d.mkdir()
    shutil.copy(SMOKE, d / "m2.toml")
    shutil.copy(ROOT / "missions" / "heavy-boxes.toml", d / "m10.toml")
    (d / "notes.txt").write_text("not a mission")
    out = tmp_path / "t.json"
    code, text = compare("--suite", str(d), "--strategies", "greedy", "--limit", "1",
                         "--seed", "5", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert rep["instances"] == ["m2"] and [r["seed"] for r in rep["per_run"]] == [5]
    [r] = rep["results"]
    assert r["runs"] == 1 and r["achieved"] == 1.0 and r["gap_pct"] is None


def test_unachieved_runs_count_in_the_rate_not_in_the_makespan():
    from muster.bench_compare import aggregate
    from muster.bench_compare_plot import build_compare

    def row(achieved: bool, makespan: float | None, dev: float | None) -> dict:
        return {"achieved": achieved, "makespan": makespan, "deviation_pct": dev,
                "path_length": 10.0, "messages_total": 4, "wall_seconds": 0.5}

    r = aggregate("greedy", None, [row(True, 40.0, 10.0), row(False, None, None)])
    assert r["achieved"] == 0.5 and r["makespan"] == 40.0 and r["gap_pct"] == 10.0
    assert r["path_length"] == 10.0 and r["wall_seconds"] == 1.0
    none = aggregate("dptss", None, [row(False, None, None)])
    assert none["achieved"] == 0.0 and none["makespan"] is None and none["gap_pct"] is None
    fig = build_compare({"mission": "m.toml", "runs_per_instance": 1, "seed": 0,
                         "results": [r, none]})  # (a strategy with nothing achieved drawn)
    assert [t.get_text() for t in fig.axes[1].texts] == ["10.0 %", "none achieved"]


@pytest.mark.parametrize("args, said", [
    (("--mission", str(SMOKE), "--strategies", "dptss,best"),
     "--strategies 'dptss,best': unknown strategy 'best'"),
    (("--mission", "nowhere.toml"), "--mission nowhere.toml: no such file"),
    (("--mission", str(SMOKE), "--runs", "0"), "--runs 0: expected at least 1"),
    (("--suite", "SUITE", "--limit", "0"), "--limit 0: expected at least 1"),
    (("--suite", "EMPTY"), "no .toml or .sm missions"),
    (("--mission", str(SMOKE), "--jobs", "0"), "--jobs 0: expected at least 1"),
    ((), "give one of --mission FILE or --suite DIR"),
    (("--mission", str(SMOKE), "--strategy-opts", "OPTS"), "has no option 'initial_pases'"),
])
def test_bad_input_exits_2_before_any_run(args, said, suite, tmp_path, monkeypatch):
    import muster.bench_compare as bench_compare

    def no_run(*a, **k):
        raise AssertionError("a run started despite the bad input")

    monkeypatch.setattr(bench_compare, "run_one", no_run)
    (tmp_path / "empty").mkdir()
    opts = tmp_path / "opts.toml"
    opts.write_text("[dptss]\ninitial_pases = 3\n")
    given = {"SUITE": str(suite), "EMPTY": str(tmp_path / "empty"), "OPTS": str(opts)}
    code, text = compare(*(given.get(a, a) for a in args))
    assert code == 2, text
    assert said in text and "Traceback" not in text
    assert len([line for line in text.splitlines() if line.strip()]) == 1  # one line


def test_a_strategy_that_refuses_a_mission_counts_as_not_achieved_there(tmp_path):
    """The bench goes on: the refusal is a run not achieved, with the strategy's one line."""
    text = SMOKE.read_text(encoding="utf-8").replace(
        'id = "look"\n', 'id = "look"\ntime_limit = 0.5\n')
    assert "time_limit = 0.5" in text
    tight = tmp_path / "tight.toml"
    tight.write_text(text, encoding="utf-8")
    out = tmp_path / "c.json"
    code, said = compare("--mission", str(tight), "--strategies", "utility", "--runs", "1",
                         "--json", str(out))
    assert code == 0, said
    rep = json.loads(out.read_text())
    (r,) = rep["results"]
    assert r["achieved"] == 0.0 and r["makespan"] is None
    (run,) = rep["per_run"]
    assert "look" in run["refused"] and "Traceback" not in said


def test_runs_in_worker_processes_give_the_report_of_a_serial_run(suite, tmp_path):
    reports = []
    for jobs in ("1", "2"):
        out = tmp_path / f"c{jobs}.json"
        code, said = compare("--suite", str(suite), "--strategies", "dptss,greedy", "--jobs",
                             jobs, "--json", str(out))
        assert code == 0, said
        reports.append(json.loads(out.read_text()))
    strip = [[{k: v for k, v in r.items() if k != "wall_seconds"} for r in rep["per_run"]]
             for rep in reports]
    assert strip[0] == strip[1] and reports[1]["jobs"] == 2


def test_solve_seconds_measures_a_toml_missions_gap_against_muster_solve(tmp_path):
    out = tmp_path / "c.json"
    code, text = compare("--mission", str(SMOKE), "--strategies", "greedy", "--runs", "1",
                         "--solve-seconds", "10", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    ref = rep["references"]["smoke"]
    assert ref["kind"] == "solve" and ref["status"] == "optimal"
    (run,) = rep["per_run"]
    assert run["optimum"] == ref["makespan"]
    assert rep["results"][0]["gap_pct"] == pytest.approx(
        (run["makespan"] - ref["makespan"]) / ref["makespan"] * 100.0, abs=1e-3)
    assert rep["results"][0]["gap_pct"] >= 0.0  # (no strategy beats the optimum)


def test_solve_seconds_keeps_psplibs_optimum(suite, tmp_path):
    out = tmp_path / "c.json"
    code, text = compare("--suite", str(suite), "--strategies", "greedy", "--limit", "1",
                         "--solve-seconds", "5", "--json", str(out))
    assert code == 0, text
    assert json.loads(out.read_text())["references"]["j301_1"] == {"kind": "psplib",
                                                                  "makespan": 43.0}


def test_negative_solve_seconds_exits_2_before_any_run():
    code, text = compare("--mission", str(SMOKE), "--solve-seconds", "-1")
    assert code == 2 and "--solve-seconds -1" in text

"""`muster bench quality` and `muster bench core`: they run what they say, compute the
deviations from the table they were given, and refuse bad input with exit code 2."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missions.psplib import DATA_DIR
from muster.cli import app

PSPLIB = DATA_DIR
KEYS = {"suite", "strategy", "instances", "mean_deviation_pct", "max_deviation_pct",
        "optimal_hits", "failed", "wall_seconds", "results"}


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    """A three-instance suite named j30, with PSPLIB's optimum table beside it."""
    d = tmp_path / "j30"
    d.mkdir()
    for name in ("j301_1", "j301_2", "j301_3"):
        shutil.copy(PSPLIB / "j30" / f"{name}.sm", d)
    shutil.copy(PSPLIB / "j30opt.sm", tmp_path / "j30opt.sm")
    return d


def bench(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(app, ["bench", *args])
    return res.exit_code, res.output


def test_quality_report_against_the_optimum_table_found_beside_the_suite(suite, tmp_path):
    out = tmp_path / "q.json"
    code, text = bench("quality", "--suite", str(suite), "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert KEYS <= rep.keys() and rep["strategy"] == "dptss" and rep["failed"] == 0
    assert rep["strategy_options"]["initial_passes"] == 400  # what ran, defaults too
    optimum = {"j301_1": 43, "j301_2": 47, "j301_3": 47}  # from j30opt.sm
    assert [r["instance"] for r in rep["results"]] == list(optimum)
    for r in rep["results"]:
        assert r["optimum"] == optimum[r["instance"]] and r["makespan"] >= r["optimum"]
        assert r["deviation_pct"] == pytest.approx((r["makespan"] / r["optimum"] - 1) * 100,
                                                   abs=1e-3)
    devs = [r["deviation_pct"] for r in rep["results"]]
    assert rep["mean_deviation_pct"] == pytest.approx(sum(devs) / 3, abs=1e-3)
    assert rep["max_deviation_pct"] == pytest.approx(max(devs), abs=1e-3)
    assert rep["optimal_hits"] == sum(d == 0 for d in devs)
    assert "mean deviation" in text and "3/3" in text  # the table, and the progress


def test_a_suite_kept_in_the_repository_is_found_by_name(tmp_path):
    out = tmp_path / "q.json"
    code, text = bench("quality", "--suite", "j30", "--limit", "1", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert Path(rep["suite"]) == DATA_DIR / "j30" and rep["instances"] == 1
    assert Path(rep["optimum_table"]) == DATA_DIR / "j30opt.sm"
    assert rep["results"][0]["instance"] == "j301_1" and rep["results"][0]["optimum"] == 43


def test_a_plain_two_column_table_and_the_greedy_strategy(suite, tmp_path):
    table = tmp_path / "plain.txt"
    table.write_text("# instance makespan\nj301_1 40\nj301_2 47\n")
    out = tmp_path / "g.json"
    code, text = bench("quality", "--suite", str(suite), "--opt", str(table), "--strategy",
                       "greedy", "--limit", "2", "--jobs", "2", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert rep["strategy"] == "greedy" and rep["instances"] == 2
    first = rep["results"][0]
    assert first["optimum"] == 40 and first["deviation_pct"] == pytest.approx(
        (first["makespan"] / 40 - 1) * 100, abs=1e-3)


@pytest.mark.parametrize("args, msg", [
    (("--suite", "nowhere"), "not a directory"),
    (("--suite", "j31"), "suites kept in the repository: j30, j60, j120"),
    (("--strategy", "best"), "--strategy"),
    (("--jobs", "0"), "--jobs"),
    (("--opt", "missing.txt"), "no such file"),
])
def test_quality_refuses_bad_input(suite, args, msg):
    base = {"--suite": str(suite)}
    argv = ["quality", "--suite", base["--suite"], *args] if args[0] != "--suite" else \
        ["quality", *args]
    code, text = bench(*argv)
    assert code == 2, text
    assert msg in text and "Traceback" not in text


def test_quality_refuses_a_table_that_names_no_instance(suite, tmp_path):
    table = tmp_path / "other.txt"
    table.write_text("j601_1 77\n")
    code, text = bench("quality", "--suite", str(suite), "--opt", str(table))
    assert code == 2 and "no row matches" in text and "Traceback" not in text


def test_core_bench_measures_each_size_in_a_process_of_its_own(tmp_path):
    out = tmp_path / "core.json"
    code, text = bench("core", "--robots", "3,4", "--tasks-per-robot", "3", "--json", str(out))
    assert code == 0, text
    rows = json.loads(out.read_text())["results"]
    assert [(r["robots"], r["tasks"]) for r in rows] == [(3, 9), (4, 12)]
    for r in rows:
        assert r["finished"] and r["achieved"] and r["decisions"] > 0
        assert r["decisions_per_second"] > 0 and r["events"] >= r["decisions"]
        shares = r["core_share"] + r["world_share"] + r["bus_share"]
        assert r["core_share"] > 0 and r["world_share"] > 0 and abs(shares - 1.0) < 0.01
        assert r["peak_memory_mb"] > 30  # a Python process with numpy and the cores loaded
    assert "decisions / core s" in text and "4 robots" in text


def test_core_bench_stops_a_size_at_its_time_limit_and_says_how_far_it_got(tmp_path):
    out = tmp_path / "core.json"
    # 15 s: time for the child to import, build 300 tasks and take its first step even on a
    # loaded machine (at 8 s a busy one stopped it before any progress line), far short of
    # the run's minute
    code, text = bench("core", "--robots", "100", "--time-limit", "15", "--json", str(out))
    assert code == 0, text
    [row] = json.loads(out.read_text())["results"]
    assert not row["finished"] and row["wall_seconds"] < 40 and row["tasks"] == 300
    assert row["sim_time"] > 0 and row["events"] > 0  # from the child's last progress line
    assert "stopped at the time limit" in text and "Traceback" not in text


def test_core_bench_refuses_an_unknown_strategy():
    code, text = bench("core", "--strategy", "best")
    assert code == 2 and "--strategy" in text and "Traceback" not in text


def test_core_bench_refuses_a_bad_strategy_option_before_any_size_runs(monkeypatch):
    import muster.bench_core as bench_core

    def no_run(*args, **kwargs):
        raise AssertionError("a size ran despite the bad option")

    monkeypatch.setattr(bench_core, "measure_apart", no_run)
    for opt, said in (("initial_pases=3", "has no option 'initial_pases'"),
                      ("initial_passes=lots", "initial_passes='lots': expected int")):
        code, text = bench("core", "--robots", "2", "--strategy-opt", opt)
        assert code == 2 and said in text and "Traceback" not in text, text
    code, text = bench("core", "-s", "greedy", "--strategy-opt", "initial_passes=3")
    assert code == 2 and "'greedy' has no option 'initial_passes'" in text, text


def test_core_bench_runs_each_size_with_the_strategy_options_and_records_them(tmp_path):
    from muster.bench_core import measure

    out = tmp_path / "core.json"
    code, text = bench("core", "--robots", "1", "--tasks-per-robot", "2", "--strategy-opt",
                       "initial_passes=3", "--json", str(out))
    assert code == 0, text
    [row] = json.loads(out.read_text())["results"]  # (from the size's child process)
    assert row["strategy"] == "dptss" and row["strategy_options"]["initial_passes"] == 3
    assert row["strategy_options"]["repair_passes"] == 8  # (the defaults are recorded too)
    row = measure(2, 1, 3, "greedy")  # in process; greedy has no options
    assert row["strategy"] == "greedy" and row["strategy_options"] == {}


def test_a_core_size_child_gets_the_same_strategy_options():
    from muster.bench_core import child_argv
    from muster.strategy_cli import resolve

    name, opts = resolve("dptss", ["initial_passes=3", "plan_tolerance=0.5"])
    cmd = child_argv(6, 2, 3, name, opts)
    assert cmd[-6:] == ["--strategy", "dptss", "--strategy-opt", "initial_passes=3",
                        "--strategy-opt", "plan_tolerance=0.5"]
    assert resolve(cmd[-5], cmd[-3::2]) == (name, opts)

"""`muster bench team-size` (DPTSS Fig. 1): per team size and seed the mission's fleet resized
at random starts, items fixed; the report's results per (strategy, size), the trend line, the
two-panel PNG; bad input refused with exit code 2 before anything runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missions.dump import dumps_mission
from missions.generate import warehouse_like
from muster.cli import app

KEYS = {"strategy", "robots", "runs", "achieved", "completion_time", "path_length",
        "messages_total", "wall_seconds"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def small(tmp_path: Path) -> Path:
    """Four items to carry to the centre, as a mission file."""
    p = tmp_path / "small.toml"
    p.write_text(dumps_mission(warehouse_like(4, 2, seed=7)), encoding="utf-8")
    return p


def bench(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(app, ["bench", "team-size", *args])
    return res.exit_code, res.output


def test_two_team_sizes_two_seeds(small, tmp_path):
    out = tmp_path / "t.json"
    code, text = bench("--mission", str(small), "--robots", "1,3", "--seeds", "2", "--json",
                       str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert rep["mission"] == str(small) and rep["seeds"] == 2 and rep["seed"] == 0
    assert [(r["strategy"], r["robots"]) for r in rep["results"]] == [("dptss", 1),
                                                                      ("dptss", 3)]
    for r in rep["results"]:
        assert set(r) == KEYS and r["runs"] == 2 and r["achieved"] == 1.0
        assert set(r["completion_time"]) == set(r["path_length"]) == {"mean", "stdev"}
        assert r["path_length"]["mean"] > 0 and r["messages_total"] > 0
    one, three = rep["results"]
    assert three["completion_time"]["mean"] < one["completion_time"]["mean"]
    starts = {(r["robots"], r["seed"]): r["starts"] for r in rep["per_run"]}
    assert starts[(3, 0)] != starts[(3, 1)] and len(starts[(3, 0)]) == 3
    png = out.with_suffix(".png")
    assert rep["plot"] == str(png) and png.read_bytes()[:8] == PNG_MAGIC
    assert "paper's trend" in text and "4/4" in text and "time s" in text
    assert rep["trend"]["dptss"]["time_falls"] is True


def test_each_run_moves_the_robots_not_the_items(small, monkeypatch):
    import muster.bench_team_size as bench_team_size
    from muster.bench_team_size_plan import load_mission

    seen = []
    real = bench_team_size.simulate
    monkeypatch.setattr(bench_team_size, "simulate",
                        lambda m, o: seen.append((m, o.seed)) or real(m, o))
    mission = load_mission(str(small))
    for s in (0, 1):
        bench_team_size.run_one(mission, "dptss", None, 2, s)
    (a, sa), (b, sb) = seen
    assert (sa, sb) == (0, 1)  # the sim's seed is the run's
    assert a.items == b.items == mission.items and a.tasks == mission.tasks
    assert [r.pose for r in a.robots] != [r.pose for r in b.robots]


def test_the_trend_is_read_from_the_results():
    from muster.bench_team_size import aggregate, trend, trend_line

    def row(n: int, t: float, path: float) -> dict:
        return {"achieved": True, "completion_time": t, "path_length": path,
                "messages_total": 10, "wall_seconds": 0.1, "robots": n}

    falls = [aggregate("a", 2, [row(2, 100.0, 50.0)]), aggregate("a", 8, [row(8, 40.0, 55.0)])]
    assert trend(falls)["a"]["holds"] is True
    spread = [aggregate("b", 2, [row(2, 100.0, 50.0)]), aggregate("b", 8, [row(8, 40.0, 90.0)])]
    rises = [aggregate("c", 2, [row(2, 40.0, 50.0)]), aggregate("c", 8, [row(8, 90.0, 50.0)])]
    verdict = trend(spread + rises)
    assert verdict["b"]["holds"] is False and verdict["b"]["time_falls"] is True
    assert verdict["c"]["time_falls"] is False
    assert "b does not hold" in trend_line(verdict)
    assert trend([aggregate("d", 2, [row(2, 1.0, 1.0)])])["d"]["holds"] is None


@pytest.mark.parametrize("args, said", [
    (("--robots", "0"), "--robots '0': every size must be at least 1"),
    (("--robots", "x"), "--robots 'x': expected sizes like"),
    (("--robots", "2,2"), "--robots '2,2': a team size is given twice"),
    (("--strategies", "dptss,best"), "--strategies 'dptss,best': unknown strategy 'best'"),
    (("--mission", "nowhere.toml"), "--mission nowhere.toml: no such file"),
    (("--seeds", "0"), "--seeds 0: expected at least 1"),
    (("--jobs", "0"), "--jobs 0: expected at least 1"),
    (("--robots", "400"), "--robots 400:"),  # (400 robots do not fit in the small arena)
])
def test_bad_input_exits_2_before_any_run(args, said, small, monkeypatch):
    import muster.bench_team_size as bench_team_size

    def no_run(*a, **k):
        raise AssertionError("a run started despite the bad input")

    monkeypatch.setattr(bench_team_size, "run_one", no_run)
    code, text = bench("--mission", str(small), *args)
    assert code == 2, text
    assert said in text and "Traceback" not in text
    assert len([line for line in text.splitlines() if line.strip()]) == 1  # one line

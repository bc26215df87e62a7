"""`muster bench survey`: SURVEY §3 at a small size, every strategy on the same survey
missions; the report per strategy and per chosen robot R1..R10, Fig. 12's PNG, and bad input
refused with exit code 2 before anything runs."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from missions.generate import survey_mission
from missions.model import Robot
from muster.bench_survey_metrics import chosen_robots, convergence_times, start_distances
from muster.cli import app

KEYS = {"strategy", "runs", "achieved", "distance_m", "convergence_s", "makespan",
        "wall_seconds", "robots", "strategy_options"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def bench(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(app, ["bench", "survey", *args])
    return res.exit_code, res.output


def test_two_strategies_on_small_survey_missions(tmp_path):
    out = tmp_path / "s.json"
    code, text = bench("--robots", "10", "--subtasks", "2", "--runs", "2", "--strategies",
                       "dptss,alliance", "--json", str(out))
    assert code == 0, text
    rep = json.loads(out.read_text())
    assert (rep["robots"], rep["subtasks"], rep["seed"], rep["runs"]) == (10, 2, 0, 2)
    assert [r["strategy"] for r in rep["results"]] == ["dptss", "alliance"]
    for r in rep["results"]:
        assert set(r) == KEYS and r["runs"] == 2 and r["achieved"] == 1.0
        assert r["distance_m"] > 0 and r["convergence_s"] > 0 and r["makespan"] > 0
        assert [a["rank"] for a in r["robots"]] == list(range(1, 11))
        starts = [a["start_m"] for a in r["robots"]]
        assert starts == sorted(starts)  # R1 nearest ... R10 farthest
    for run in rep["per_run"]:
        mission = survey_mission(10, 2, run["seed"])
        places = [t.location for t in mission.tasks]
        for a in run["ranked"]:
            pose = mission.robot_by_id[a["robot"]].pose[:2]
            # (no robot reaches a subtask driving less than the straight line to the nearest)
            assert a["distance_m"] >= min(math.dist(pose, p) for p in places) - 1e-3
            assert a["convergence_s"] is not None and a["convergence_s"] > 0
    png = out.with_suffix(".png")
    assert rep["plot"] == str(png) and png.read_bytes()[:8] == PNG_MAGIC
    assert "Fig. 12" in text and "R10" in text and "4/4" in text  # tables and progress


def test_the_chosen_robots_are_evenly_spaced_ranks_of_the_start_distance():
    start = {f"r{i}": float(d) for i, d in enumerate([9, 0, 5, 1, 7, 3, 2, 8, 4, 6, 10, 11])}
    chosen = chosen_robots(start, 4)
    assert [start[r] for r in chosen] == [0.0, 4.0, 7.0, 11.0]  # ranks 0, 4, 7, 11 of 12
    assert chosen_robots({"a": 1.0, "b": 1.0, "c": 0.5}, 10) == ["c", "a", "b"]  # all, ties by id
    assert chosen_robots({"a": 2.0}, 10) == ["a"]


def test_start_distance_is_to_the_nearest_subtask():
    m = survey_mission(10, 2, seed=1)
    m = m.__class__(**{**m.__dict__, "robots": (Robot("r1", "high", (0.0, 0.0, 0.0)),)})
    (a, b) = (t.location for t in m.tasks)
    assert start_distances(m) == {"r1": round(min(math.hypot(*a), math.hypot(*b)), 3)}


def test_convergence_is_the_first_coalition_start_with_the_robot_in_it():
    tasks = [
        {"id": "t1", "start": 12.0, "end": 14.0, "coalition": ["r1", "r2"],
         "attempts": [{"coalition": ["r1", "r3"], "start": 5.0, "end": 6.0}]},
        {"id": "t2", "start": 9.0, "end": 11.0, "coalition": ["r3", "r4"]},
        {"id": "t3", "start": None, "end": None, "coalition": []},  # (never started)
    ]
    assert convergence_times(tasks) == {"r1": 5.0, "r2": 12.0, "r3": 5.0, "r4": 9.0}


@pytest.mark.parametrize("args, said", [
    (("--strategies", "dptss,best"), "--strategies 'dptss,best': unknown strategy 'best'"),
    (("--runs", "0"), "--runs 0: expected at least 1"),
    (("--robots", "3", "--subtasks", "4"), "--subtasks 4: more subtasks than --robots 3"),
    (("--subtasks", "0"), "--subtasks 0: expected at least 1"),
    (("--jobs", "0"), "--jobs 0: expected at least 1"),
    (("--strategies", "dptss,dptss"), "'dptss' is given twice"),
    (("--strategies", "dptss", "--strategy-opts", "OPTS"), "has no option 'initial_pases'"),
])
def test_bad_input_exits_2_before_any_run(args, said, tmp_path, monkeypatch):
    import muster.bench_survey as bench_survey

    def no_run(*a, **k):
        raise AssertionError("a run started despite the bad input")

    monkeypatch.setattr(bench_survey, "run_one", no_run)
    opts = tmp_path / "opts.toml"
    opts.write_text("[dptss]\ninitial_pases = 3\n")
    code, text = bench(*(str(opts) if a == "OPTS" else a for a in args))
    assert code == 2, text
    assert said in text and "Traceback" not in text
    assert len([line for line in text.splitlines() if line.strip()]) == 1  # one line


def test_the_default_list_names_the_survey_strategies_and_refuses_unregistered_ones(
        monkeypatch):
    from agent import strategies
    from muster.bench_survey_plan import DEFAULT_STRATEGIES

    assert DEFAULT_STRATEGIES.split(",") == ["alliance", "market", "pso", "qlearn", "dptss"]
    missing = [n for n in DEFAULT_STRATEGIES.split(",") if n not in strategies.names()]
    if missing:  # (until pso and qlearn are registered, the default is bad input naming them)
        code, text = bench("--runs", "1")
        assert code == 2 and f"unknown strategy {missing[0]!r}" in text

"""`planned` under `muster up` (issue 15): real router, world, monitor and one agent process
per robot on 127.0.0.1, all reading the schedule `muster up` solved into the run directory.
Achieved with the schedule's coalitions; a planned robot killed leaves its tasks undone, and
the run ends not achieved saying so (nobody re-plans, nobody takes its tasks); a schedule that
does not match the mission is refused before any process starts (exit 2)."""

from __future__ import annotations

import json

import pytest

from monitor.invariants import check

from tests.integration.uprun import assert_all_gone, finish, mission_of, muster, start_up

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(180)]


def planned_robots(run_dir) -> dict[str, list[str]]:
    schedule = json.loads((run_dir / "schedule.json").read_text())
    assert schedule["status"] == "optimal"
    return {s["task"]: sorted(s["robots"]) for s in schedule["schedule"]}


def test_planned_runs_the_solved_schedule_with_one_process_per_robot(procs, tmp_path):
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, "missions/smoke.toml", "--speed", "10", "-s", "planned",
                  "--solve-seconds", "10")
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    assert run.summary["achieved"] is True and run.summary["strategy"] == "planned"
    assert "planned: solving smoke" in run.output
    got = {t["id"]: sorted(t["coalition"]) for t in run.summary["tasks"]}
    assert got == planned_robots(run_dir)
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_a_killed_planned_robot_ends_the_run_not_achieved_and_says_why(procs, tmp_path):
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, "missions/smoke.toml", "--speed", "5", "-s", "planned",
                  "--solve-seconds", "10", "--kill", "r1@3")
    run = finish(up, run_dir)
    assert run.rc == 1, run.output
    s = run.summary
    assert s["achieved"] is False
    assert s["reason"].startswith("not achievable as planned: push-box: planned robot r1 lost")
    planned = planned_robots(run_dir)
    awards = [e for e in run.events if e["kind"] == "award"]
    assert awards and all(sorted(e["roles"]) == planned[e["task"]] for e in awards)
    dead = {p["pid"] for p in s["processes"] if p["name"] == "r1"}
    assert_all_gone(run, tuple(dead))


def test_a_schedule_for_another_mission_exits_2_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schedule": [{"task": "nope", "start": 0, "end": 1,
                                             "robots": ["r1"]}]}))
    res = muster("up", "missions/smoke.toml", "--headless", "-s", "planned",
                 "--strategy-opt", f"schedule={bad}", "--run-dir", str(tmp_path / "run"))
    assert res.returncode == 2, res.stdout + res.stderr
    assert "task 'nope' is not in mission 'smoke'" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1

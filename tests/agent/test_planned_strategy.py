"""`planned` (issue 15): muster solve's schedule carried out by the robots in `muster sim`, the
same robots on every task and the solver's makespan when nothing deviates; a lost planned
robot leaves its tasks undone (nobody else takes them) and the run says why; a schedule that
does not match the mission is refused in one line, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from agent.strategies import Unsupported
from agent.strategies.planned import PlannedOptions
from missions.loader import load_mission
from monitor.invariants import check
from muster import cli
from muster.planned_schedule import with_schedule
from muster.sim.engine import SimOptions, simulate

ROOT = Path(__file__).resolve().parents[2]


def solved(name: str, tmp_path: Path):
    mission = load_mission(ROOT / "missions" / f"{name}.toml")
    opts = with_schedule("planned", None, mission, tmp_path / "schedule.json", 20.0)
    report = json.loads(Path(opts.schedule).read_text())
    assert report["status"] == "optimal"
    return mission, opts, report


@pytest.mark.parametrize("name", ["smoke", "heavy-boxes"])
def test_planned_reproduces_the_schedule_when_nothing_deviates(name, tmp_path):
    mission, opts, report = solved(name, tmp_path)
    r = simulate(mission, SimOptions(strategy="planned", strategy_options=opts))
    assert r.achieved and check(r.events, mission) == []
    planned = {s["task"]: sorted(s["robots"]) for s in report["schedule"]}
    assert {t["id"]: sorted(t["coalition"]) for t in r.tasks} == planned
    # Within 5 % of the plan, either way. The solver rounds every duration and drive up to
    # 1/100 s, and measures a push's drive to the box's centre, where the sim's pushers stand
    # behind its face (a shorter drive; a longer one when the box is in the way), and CP-SAT
    # may return any of several optimal schedules (two workers): measured smoke 27.96 against
    # 28.47 s, heavy-boxes 66.82 and 68.02 against 68.62 s for two of its optima.
    span = report["makespan"]
    assert abs(r.makespan - span) <= 0.05 * span


def test_a_lost_planned_robot_leaves_its_tasks_undone_and_the_run_says_why(tmp_path):
    mission, opts, report = solved("smoke", tmp_path)
    r = simulate(mission, SimOptions(strategy="planned", strategy_options=opts,
                                     kills=(("r1", 2.0),)))
    assert not r.achieved
    assert "push-box: planned robot r1 lost" in r.reason
    # Nobody takes over what the plan gave r1 (no re-planning, no reassignment).
    planned = {s["task"]: set(s["robots"]) for s in report["schedule"]}
    awards = [e for e in r.events if e["kind"] == "award"]
    assert awards and all(set(e["roles"]) == planned[e["task"]] for e in awards)
    done = {e["task"] for e in r.events if e["kind"] == "task_achieved"}
    assert "push-box" not in done and "meet" not in done
    assert r.makespan < 1000  # (it ended once the rest was done, not at the time limit)


def test_a_schedule_for_another_mission_is_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schedule": [{"task": "nope", "start": 0, "end": 1,
                                             "robots": ["r1"]}]}))
    mission = load_mission(ROOT / "missions" / "smoke.toml")
    with pytest.raises(Unsupported, match="task 'nope' is not in mission 'smoke'"):
        simulate(mission, SimOptions(strategy="planned",
                                     strategy_options=PlannedOptions(schedule=str(bad))))


@pytest.mark.parametrize("content, said", [
    ({"schedule": [{"task": "push-box", "start": 0, "end": 1, "robots": ["r9"]}]},
     "robot 'r9' is not in mission 'smoke'"),
    ({"schedule": [{"task": "look", "start": 0, "end": 1, "robots": ["r1"]}]},
     "task 'look': robots r1 cannot fill its roles"),
    ({"makespan": 3}, "not a muster solve JSON"),
])
def test_sim_with_a_bad_schedule_file_exits_2_in_one_line(content, said, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(content))
    res = CliRunner().invoke(cli.app, ["sim", str(ROOT / "missions/smoke.toml"), "-s",
                                       "planned", "--strategy-opt", f"schedule={bad}",
                                       "--run-dir", str(tmp_path / "run"), "-q"])
    assert res.exit_code == 2, res.output
    assert said in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1


def test_sim_without_a_schedule_solves_the_mission_first(tmp_path):
    res = CliRunner().invoke(cli.app, ["sim", str(ROOT / "missions/smoke.toml"), "-s",
                                       "planned", "--solve-seconds", "10",
                                       "--run-dir", str(tmp_path / "run"), "--json",
                                       str(tmp_path / "out.json"), "-q"])
    assert res.exit_code == 0, res.output
    assert "planned: solving smoke" in res.output
    schedule = json.loads((tmp_path / "run" / "schedule.json").read_text())
    assert schedule["status"] == "optimal"
    assert json.loads((tmp_path / "out.json").read_text())["achieved"] is True

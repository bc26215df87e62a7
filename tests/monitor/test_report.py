"""`muster report`: on a `muster sim` run directory (summary, plots, --check, --json), on a
synthetic real-run log (wall stamps, poses), and its exit codes."""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from missions.loader import load_mission
from monitor.events import EventLog, event
from monitor.metrics import death_spots, object_tracks
from monitor.summary import SUMMARY_KEYS
from muster.cmd_report import build_report

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "missions/smoke.toml"
PNG = b"\x89PNG\r\n\x1a\n"


def muster(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "muster", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("sim") / "run"
    out = muster("sim", str(SMOKE), "--kill", "r1@5", "--run-dir", str(run), "-q")
    assert out.returncode == 0, out.stderr
    return run


def test_report_of_a_sim_run(sim_run, tmp_path):
    out = muster("report", str(sim_run), "--check", "--json", str(tmp_path / "report.json"))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "invariants: all hold" in out.stdout and "achieved" in out.stdout
    assert "death of r1 @ 5.00" in out.stdout
    for name in ("gantt.png", "trajectories.png"):
        w, h = png_size(sim_run / name)
        assert w > 500 and h > 200 and (sim_run / name).stat().st_size > 10_000
    report = json.loads((tmp_path / "report.json").read_text())
    saved = json.loads((sim_run / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert report["summary"][key] == saved[key], key
    assert report["path_source"] == "world" and report["path_length"] == saved["path_length"]
    assert report["violations"] == []
    assert report["recoveries"][0]["robot"] == "r1" and report["recoveries"][0]["clock"] == "sim"
    meet = report["messages_per_task"]["meet"]
    assert meet["award"] >= 1 and meet["join"] >= 2
    assert sum(sum(v.values()) for v in report["messages_per_task"].values()) \
        < report["summary"]["messages_total"]  # statuses belong to no task


def test_report_from_wall_stamped_log_with_poses(tmp_path):
    """What a real run's monitor writes: wall stamps, poses; no summary.json."""
    walls = iter(100.0 + 0.01 * i for i in range(1000))
    log = EventLog(tmp_path / "events.jsonl", clock=lambda: next(walls))
    log.add(0, "run_start", mission="smoke", strategy="dptss", robots=["r1", "r2", "r3"], seed=0)
    for i in range(6):
        log.add(i, "pose", robot="r2", x=1.0 + i, y=1.0, battery=900.0)
    log.add(1, "award", task="meet", auction_id="m1", auctioneer="r1", members=["r1", "r2"])
    log.add(2, "task_started", task="meet", auction_id="m1", robots=["r1", "r2"])
    log.add(3, "robot_killed", robot="r2")
    log.add(3.1, "robot_dead", robot="r2")
    log.add(4, "award", task="meet", auction_id="m1.b", auctioneer="r1", members=["r1", "r3"])
    log.add(4, "reassigned", task="meet", auction_id="m1", robots=["r1", "r3"], freed_at=3.1)
    log.close()
    shutil.copy(SMOKE, tmp_path / "mission.toml")
    r = build_report(tmp_path, check=True)
    assert r.path_source == "poses" and r.path_length == {"r2": 5.0}
    rec = r.recoveries[0]
    assert rec["robot"] == "r2" and rec["clock"] == "wall" and rec["reassigned"] == ("meet",)
    assert rec["detection_s"] == pytest.approx(0.01) and rec["reassign_s"] == pytest.approx(0.03)
    assert r.summary["reallocations"] == 1 and r.summary["wall_seconds"] == pytest.approx(0.12)
    assert {Path(p).name for p in r.plots} == {"gantt.png", "trajectories.png"}


def test_death_spots_and_object_tracks_for_the_trajectory_plot():
    log = [event(0, "pose", robot="r1", x=1.0, y=1.0, battery=9.0),
           event(2, "pose", robot="r1", x=2.0, y=1.5, battery=9.0),
           event(2, "object", id="box1", x=4.0, y=4.0, theta=0.0, held_by=""),
           event(3, "robot_killed", robot="r1"),
           event(3.5, "pose", robot="r1", x=9.0, y=9.0, battery=9.0),  # its body, pushed on
           event(3.6, "robot_dead", robot="r1"),
           event(4, "robot_dead", robot="r2"),  # a cut: r2 comes back
           event(5, "robot_alive", robot="r2"),
           event(6, "robot_dead", robot="r3"),  # never moved
           event(6, "object", id="box1", x=5.0, y=4.5, theta=0.25, held_by="r4"),
           event(7, "run_end", achieved=False, reason="test"),
           event(8, "robot_dead", robot="r4")]  # the shutdown
    spots = death_spots(log, {"r3": (7.0, 7.0), "r4": (0.0, 0.0)})
    assert spots == [("r1", 2.0, 1.5), ("r3", 7.0, 7.0)]
    assert object_tracks(log) == {"box1": [(2, 4.0, 4.0, 0.0), (6, 5.0, 4.5, 0.25)]}


def test_check_exit_codes(tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    shutil.copy(SMOKE, bad / "mission.toml")
    log = EventLog(bad / "events.jsonl")
    log.add(0, "run_start", mission="smoke", strategy="dptss", robots=["r1", "r2", "r3"], seed=0)
    log.add(1, "task_achieved", task="look", robots=["r3"])
    log.add(2, "task_achieved", task="look", robots=["r3"])
    log.add(3, "run_end", achieved=False, makespan=2.0, reason="test")
    log.close()
    out = muster("report", str(bad), "--check", "--no-plots")
    assert out.returncode == 1, out.stdout + out.stderr
    assert "[achieved-once]" in out.stdout and "look achieved again" in out.stdout
    assert not (bad / "gantt.png").exists()

    out = muster("report", str(tmp_path / "missing"), "--check")
    assert out.returncode == 2 and "no such run directory" in out.stderr
    assert "Traceback" not in out.stderr
    (tmp_path / "nomission").mkdir()
    (tmp_path / "nomission" / "events.jsonl").write_text((bad / "events.jsonl").read_text())
    out = muster("report", str(tmp_path / "nomission"))
    assert out.returncode == 2 and "mission.toml" in out.stderr
    (bad / "mission.toml").write_text("[mission]\nid = 'x'\nnonsense = 1\n")
    out = muster("report", str(bad), "--check")
    assert out.returncode == 2 and "mission.toml" in out.stderr and "Traceback" not in out.stderr


def test_the_gantt_shades_by_the_bound_the_launcher_ran_with_and_says_its_reason(
        tmp_path, monkeypatch):
    """A run stopped as stalled with --stall-timeout 50: the monitor's run_end only says it
    was stopped; the launcher's summary says why and with which bound."""
    import monitor.gantt

    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(SMOKE, run / "mission.toml")
    log = EventLog(run / "events.jsonl")
    log.add(0, "run_start", mission="smoke", strategy="dptss", robots=["r1", "r2", "r3"], seed=0)
    log.add(1, "task_achieved", task="carry-can", robots=["r2"])
    log.add(70, "run_end", achieved=False, makespan=None, reason="monitor stopped")
    log.close()
    (run / "summary.json").write_text(json.dumps(
        {"achieved": False, "reason": "stalled: push-box gave it up", "stall_bound": 50.0}))
    seen: dict = {}
    real = monitor.gantt.plot_gantt

    def spy(events, mission, path, title="", stall_bound=0.0, reason=""):
        seen.update(stall_bound=stall_bound, reason=reason)
        return real(events, mission, path, title, stall_bound, reason)

    monkeypatch.setattr(monitor.gantt, "plot_gantt", spy)
    build_report(run)
    assert seen == {"stall_bound": 50.0, "reason": "stalled: push-box gave it up"}
    fig = monitor.gantt.build_gantt(
        [event(0, "run_start"), event(1, "task_achieved", task="carry-can", robots=["r2"]),
         event(70, "run_end", achieved=False, reason="monitor stopped")],
        load_mission(SMOKE), stall_bound=50.0, reason=seen["reason"])
    ax = fig.axes[0]
    assert "stalled" in ax.get_title() and "monitor stopped" not in ax.get_title()
    assert [a for a in ax.get_children() if a.get_gid() == "stall"]  # 1 -> 70: 69 s >= 50

"""`muster watch` attached late: the run's log gives what happened before it came (deaths,
kills, revives, reallocations); kills and the run's end keep coming from the log."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from monitor.events import event
from monitor.state import MissionState
from muster.watch_source import GONE_FOR, RunSource, resume_from_log
from protocol.keys import MONITOR_NODE, WORLD_NODE
from tests.monitor.statekit import smoke


class QuietBus:
    """A bus nothing arrives on."""

    class stats:
        rejected: Counter = Counter()

    def poll(self, timeout: float = 0.0) -> int:
        return 0


def write(path: Path, *recs: dict) -> None:
    with open(path, "a", encoding="utf-8") as fh:
        for rec in recs:
            fh.write(json.dumps(rec) + "\n")


HISTORY = (
    event(0.0, "run_start", mission="smoke", robots=["r1", "r2", "r3"]),
    *(event(0.1, "robot_alive", robot=r) for r in ("r1", "r2", "r3")),
    event(1.0, "award", task="push-box", auction_id="p1", auctioneer="r2", members=["r2"],
          roles={"r2": 0}),
    event(2.0, "task_started", task="push-box", auction_id="p1", robots=["r2"]),
    event(3.0, "robot_killed", robot="r2"),
    event(3.01, "robot_dead", robot="r2"),
    event(3.02, "task_interrupted", task="push-box", auction_id="p1", robots=["r2"],
          reason="member lost"),
    event(4.0, "award", task="push-box", auction_id="p2", auctioneer="r1", members=["r1"],
          roles={"r1": 0}),
    event(4.0, "reassigned", task="push-box", robots=["r1"], freed_at=3.01),
    event(5.0, "robot_killed", robot="r3"),
    event(5.01, "robot_dead", robot="r3"),
    event(6.0, "robot_alive", robot="r3"),  # revived
)


def test_a_late_view_learns_deaths_kills_revives_and_reallocations_from_the_log(tmp_path):
    log = tmp_path / "events.jsonl"
    write(log, *HISTORY)
    state = MissionState(smoke())
    offset = resume_from_log(state, log)
    assert offset == log.stat().st_size
    r = state.robots
    assert r["r2"].alive is False and r["r2"].killed
    assert r["r3"].alive is True and not r["r3"].killed and r["r1"].alive is True
    assert state.observer.reallocations == 1 and state.observer.dead == {"r2", "r3"}
    assert any("push-box reassigned to r1" in f.text for f in state.feed)
    assert resume_from_log(MissionState(smoke()), tmp_path / "none.jsonl") == 0


def test_kills_and_the_run_end_keep_coming_from_the_log(tmp_path):
    log = tmp_path / "events.jsonl"
    write(log, *HISTORY)
    state = MissionState(smoke())
    now = [100.0]
    src = RunSource(QuietBus(), state, tmp_path, resume_from_log(state, log), lambda: now[0])
    assert src.step() is None
    write(log, event(7.0, "robot_killed", robot="r1"))
    now[0] += 1.0
    assert src.step() is None and state.robots["r1"].killed
    with open(log, "a", encoding="utf-8") as fh:  # a line being written is not read half
        fh.write(json.dumps(event(9.5, "run_end", achieved=True))[:10])
    now[0] += 1.0
    assert src.step() is None
    with open(log, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(event(9.5, "run_end", achieved=True))[10:] + "\n")
    now[0] += 1.0
    assert src.step() == "run ended: achieved in 9.5 s"


def test_the_end_of_a_failed_run_says_why(tmp_path):
    log = tmp_path / "events.jsonl"
    write(log, event(0.0, "run_start", mission="smoke"),
          event(40.0, "run_end", achieved=False, reason="stalled: t1 stuck"))
    state = MissionState(smoke())
    src = RunSource(QuietBus(), state, tmp_path, 0, lambda: 0.0)
    assert src.step() == "run ended: stalled: t1 stuck (at 40.0 s)"


def test_without_a_run_directory_the_run_ends_when_world_and_monitor_are_gone():
    state = MissionState(smoke())
    now = [0.0]
    src = RunSource(QuietBus(), state, None, 0, lambda: now[0])
    now[0] = 50.0
    assert src.step() is None  # never seen: not an end
    state.on_liveliness(WORLD_NODE, True, now[0])
    state.on_liveliness(MONITOR_NODE, True, now[0])
    assert src.step() is None
    state.on_liveliness(WORLD_NODE, False, now[0])
    state.on_liveliness(MONITOR_NODE, False, now[0])
    assert src.step() is None
    now[0] += GONE_FOR - 0.1
    assert src.step() is None
    now[0] += 0.2
    assert src.step() == "run ended: the world and the monitor left"


def test_a_stopped_monitor_s_end_waits_for_the_launcher_to_say_why(tmp_path):
    from muster.watch_source import SUMMARY_WAIT

    log = tmp_path / "events.jsonl"
    write(log, event(0.0, "run_start", mission="smoke"),
          event(116.7, "run_end", achieved=False, reason="monitor stopped"))
    now = [0.0]
    src = RunSource(QuietBus(), MissionState(smoke()), tmp_path, 0, lambda: now[0])
    assert src.step() is None  # (the launcher is still stopping the processes)
    (tmp_path / "summary.json").write_text(json.dumps(
        {"achieved": False, "reason": "stalled: no task started for 100 sim s"}))
    now[0] += 1.0
    assert src.step() == "run ended: stalled: no task started for 100 sim s"
    other = tmp_path / "other"
    other.mkdir()
    write(other / "events.jsonl", event(9.0, "run_end", achieved=False,
                                        reason="monitor stopped"))
    src = RunSource(QuietBus(), MissionState(smoke()), other, 0, lambda: now[0])
    assert src.step() is None
    now[0] += SUMMARY_WAIT
    assert src.step() == "run ended: monitor stopped (at 9.0 s)"  # no launcher: as it is

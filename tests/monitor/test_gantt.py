"""The report's Gantt chart: its data (monitor.timeline) and its figure (monitor.gantt), from
small constructed logs on the smoke mission (robots r1, r2, r3)."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from missions.loader import load_mission
from monitor.events import event
from monitor.gantt import build_gantt, plot_gantt
from monitor.timeline import stall_spans, timeline

ROOT = Path(__file__).resolve().parents[2]
SMOKE = load_mission(ROOT / "missions/smoke.toml")
ROW = {"r1": 0, "r2": 1, "r3": 2}
BOUND = 100.0


def stalled_run() -> list[dict]:
    """meet by r1+r2; r2 killed, r3 recruited in its place; look, a 2 s job; r2 revived;
    then nothing for 377 s until the launcher stops the run."""
    return [
        event(0, "run_start", mission="smoke", strategy="dptss", robots=list(ROW), seed=0),
        event(1, "award", task="meet", auction_id="a1", auctioneer="r1", members=["r1", "r2"]),
        event(2, "task_started", task="meet", auction_id="a1", robots=["r1", "r2"]),
        event(3, "robot_killed", robot="r2"),
        event(3.1, "robot_dead", robot="r2"),
        event(3.2, "award", task="meet", auction_id="a1.b", auctioneer="r1",
              members=["r1", "r3"], coalition="a1"),
        event(3.2, "reassigned", task="meet", auction_id="a1", robots=["r1", "r3"],
              freed_at=3.1),
        event(3.5, "join", task="meet", auction_id="a1", robot="r3", ready=True, role=0),
        event(15, "task_stalled", task="meet", auction_id="a1", robot="r3",
              reason="no progress"),
        event(20, "task_achieved", task="meet", robots=["r1", "r3"]),
        event(20.5, "award", task="look", auction_id="a3", auctioneer="r1", members=["r1"]),
        event(20.6, "task_started", task="look", auction_id="a3", robots=["r1"]),
        event(22.6, "task_achieved", task="look", robots=["r1"]),
        event(30, "robot_alive", robot="r2"),
        event(400, "run_end", achieved=False, makespan=None, reason="stalled: nothing"),
    ]


def artists(fig, gid: str) -> list:
    ax = fig.axes[0]
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_timeline_reads_the_run_to_its_end():
    tl = timeline(stalled_run(), BOUND)
    assert tl.end == 400 and tl.reason.startswith("stalled")
    assert tl.stalls == ((22.6, 400),)
    by = {(b.robot, b.executing): b for b in tl.bars if b.task == "meet"}
    assert (by[("r2", True)].start, by[("r2", True)].end) == (2, 3)  # stopped at the kill
    assert (by[("r3", False)].start, by[("r3", False)].end) == (3.2, 3.5)  # recruit forming
    assert (by[("r3", True)].start, by[("r3", True)].end) == (3.5, 20)  # then at work
    assert by[("r1", True)].outcome == "achieved" and by[("r1", True)].team == ("r1", "r2")
    (h,) = tl.handovers
    assert (h.src, h.src_t, h.dst, h.dst_t) == ("r2", 3.1, "r3", 3.2)
    kinds = [(m.robot, m.t, m.kind) for m in tl.marks]
    assert kinds == [("r2", 3, "killed"), ("r2", 3.1, "dead"), ("r3", 15, "gave_up"),
                     ("r2", 30, "revived")]


def test_stall_spans_take_only_gaps_of_the_bound():
    log = [event(0, "run_start"), event(50, "task_started", task="x", auction_id="a",
                                        robots=["r1"]),
           event(149, "task_achieved", task="x", robots=["r1"]),
           event(260, "messages", counts={}),  # bookkeeping is no progress
           event(300, "task_started", task="y", auction_id="b", robots=["r1"])]
    assert stall_spans(log, BOUND, 300) == [(149, 300)]
    assert stall_spans(log, BOUND, 420) == [(149, 300), (300, 420)]
    assert stall_spans(log, 0, 420) == []


def test_gantt_covers_the_run_and_shades_the_stall():
    fig = build_gantt(stalled_run(), SMOKE, stall_bound=BOUND)
    ax = fig.axes[0]
    assert ax.get_xlim()[1] >= 400  # the old chart ended at the last record of work (30 s)
    (stall,) = artists(fig, "stall")
    assert stall.get_x() == pytest.approx(22.6) and stall.get_width() == pytest.approx(377.4)
    (end,) = artists(fig, "run-end")
    assert end.get_xdata()[0] == 400


def test_gantt_marks_revives_give_ups_and_hand_overs():
    fig = build_gantt(stalled_run(), SMOKE, stall_bound=BOUND)
    (revive,) = artists(fig, "revived")
    assert (revive.get_xdata()[0], revive.get_ydata()[0]) == (30, ROW["r2"])
    (gave_up,) = artists(fig, "gave_up")
    assert (gave_up.get_xdata()[0], gave_up.get_ydata()[0]) == (15, ROW["r3"])
    (arrow,) = artists(fig, "reassign")
    assert arrow.xyann == (3.1, ROW["r2"]) and arrow.xy == (3.2, ROW["r3"])
    entries = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "revived" in entries and "reassigned to" in entries
    assert any(e.startswith("stall: no task started") for e in entries)


def test_gantt_labels_the_bars_that_fit_a_label():
    fig = build_gantt(stalled_run(), SMOKE, stall_bound=BOUND)
    labels = {(t.get_text(), t.get_position()[1]) for t in artists(fig, "label")}
    # meet: 18 s of a 400 s run is wide enough for a label; look: 2 s is not.
    assert {y for s, y in labels if s.startswith("meet")} == {ROW["r1"], ROW["r3"]}
    assert not any(s.startswith("look") for s, _ in labels)
    # the same job in a short run is
    short = [e for e in stalled_run() if e["t"] <= 23]
    fig = build_gantt(short, SMOKE)
    assert any(t.get_text().startswith("look") for t in artists(fig, "label"))
    assert not artists(fig, "stall")


def test_gantt_png_has_the_figure_size(tmp_path):
    fig = build_gantt(stalled_run(), SMOKE, stall_bound=BOUND)
    want = tuple(int(round(v)) for v in fig.get_size_inches() * fig.dpi)
    path = plot_gantt(stalled_run(), SMOKE, tmp_path / "g" / "gantt.png", stall_bound=BOUND)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", data[16:24]) == want

"""`muster up` on a terminal: the live view's event loop drives the launcher's supervision."""

from __future__ import annotations

from types import SimpleNamespace

from missions.loader import load_mission
from monitor.state import MissionState
from muster.progress import LiveApp
from tests.monitor.statekit import ROOT


def live_app() -> LiveApp:
    watch = SimpleNamespace(alive={"r1", "world"}, world_state=None, on_message=[],
                            on_liveness=[], news=[], now=lambda: 42.0)
    state = MissionState(load_mission(ROOT / "missions/smoke.toml"))
    return LiveApp(watch, state, run_dir=None)


def test_the_view_runs_the_supervision_until_the_run_ends():
    view = live_app()
    calls = []

    def step(wait: float) -> str | None:
        calls.append(wait)
        return "achieved" if len(calls) >= 3 else None

    assert view.run(step, lambda: None, headless=True) == "achieved"
    assert calls == [0.0, 0.0, 0.0]  # (never blocks the view's loop)
    assert view.state.robots["r1"].alive is True  # who came up before the view did


def test_leaving_the_view_interrupts_the_run_and_notes_reach_the_feed():
    view = live_app()
    asked = []
    view._interrupt = lambda: asked.append(True)
    view.leave()
    assert asked == [True]
    view.note("killed r2 (pid 12) at t=3.00 [bold]")
    assert view.state.feed[-1].text == "[up] killed r2 (pid 12) at t=3.00 [bold]"
    view._step = lambda wait: "stalled: no task started"
    assert view.step() == "run ended: stalled: no task started"
    view._step = lambda wait: "achieved"
    assert view.step() == "run ended: achieved in 42.0 s"

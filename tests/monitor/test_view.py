"""The live view renders a hand-built state to text (headless: rich Console(record=True))."""

from __future__ import annotations

from rich.console import Console

from monitor.events import EventLog
from monitor.state import MissionState
from monitor.view import progress_bar, render
from protocol.messages import Status, WorldState, RobotState
from tests.monitor.statekit import Wire, award, join, smoke, task_event

W0 = 1000.0


def text_of(renderable, width: int = 150) -> str:
    console = Console(record=True, width=width, color_system=None)
    console.print(renderable)
    return console.export_text()


def scene() -> MissionState:
    """push-box achieved, look in execution by r3, meet forming (r1 + r2, r2 died and r3 was
    recruited), carry-can waiting for nothing (active)."""
    s, w = MissionState(smoke(), log=EventLog()), Wire()
    for node in ("r1", "r2", "r3", "world"):
        s.on_liveliness(node, True, W0)
    s.on_message(w.env("r3", award("push-box", "p1", "r3"), 0.5), W0 + 0.1)
    s.on_message(w.env("world", task_event("push-box", "started", "r3"), 1.0), W0 + 0.2)
    s.on_message(w.env("world", task_event("push-box", "achieved", "r3", progress=1.0), 9.0),
                 W0 + 0.9)
    s.on_message(w.env("r3", award("look", "l1", "r3"), 9.5), W0 + 1.0)
    s.on_message(w.env("world", task_event("look", "progress", "r3", progress=0.4), 11.0),
                 W0 + 1.1)
    s.on_message(w.env("r1", award("meet", "m1", "r1", "r2"), 11.0), W0 + 1.2)
    s.on_message(w.env("r1", join("meet", "m1", ready=True), 11.5), W0 + 1.3)
    s.killed("r2", W0 + 1.35)
    s.on_liveliness("r2", False, W0 + 1.4)
    s.on_message(w.env("r1", award("meet", "m1.b", "r1", "r3", coalition="m1"), 12.0), W0 + 1.5)
    s.on_message(w.env("r1", Status(robot="r1", x=5.0, y=5.0, theta=0.0, battery=150.0,
                                    state="forming", task="meet", role=0), 12.0), W0 + 1.6)
    s.on_message(w.env("world", WorldState(time=12.0, speed=5.0, robots=(
        RobotState(id="r1", x=5.0, y=5.0, theta=0.0, battery=150.0),)), 12.0), W0 + 1.7)
    s.set_rejected({"sender_mismatch": 3})
    s.tick(W0 + 1.7)
    return s


def test_the_view_shows_every_part_of_the_picture():
    out = text_of(render(scene()))
    assert "muster · smoke" in out and "t =    12.0 s (x5.0)" in out
    assert "1/4 tasks" in out and "robots 2/3 alive" in out and "(3 rejected)" in out
    assert "[██████░░░░░░░░░░░░░░░░░░]  25%" in out  # progress: 1 of 4
    lines = out.splitlines()

    def line(*words: str) -> str:
        found = [x for x in lines if all(w in x for w in words)]
        assert found, (words, out)
        return found[0]

    assert "40%" in line("executing", "look", "r3")
    assert "(2/2)" in line("forming", "meet", "r1✓, r3")
    line("active", "carry-can", "needs 1")
    line("achieved", "push-box", "@9.0s")
    assert "killed" in line("r2 ", "gripper")
    assert "15%" in line("r1 ", "forming", "meet (0)") and "meet: waiting for r3" in out
    line("meet", "forming", "r1", "r1✓, r3")  # the coalitions table
    line("look", "working", "r3")
    line("✖ r2 killed")
    line("✖ r2 lost (liveliness)")
    line("↻ meet reassigned to r1, r3")
    line("✔ push-box achieved by r3")
    assert "rejected: sender_mismatch" in out
    line("award", "3")  # message counts by type


def test_the_view_fits_a_narrow_terminal_and_an_empty_state():
    out = text_of(render(scene()), width=80)
    assert "smoke" in out and max(len(x) for x in out.splitlines()) <= 80
    empty = text_of(render(MissionState(smoke())))
    assert "0/4 tasks" in empty and "nothing yet" in empty and "none" in empty
    assert "waits on push-box" in empty


def test_highlighting_of_deaths_and_reallocations():
    console = Console(record=True, width=150, color_system="truecolor", force_terminal=True)
    console.print(render(scene()))
    html = console.export_html(inline_styles=True)
    death = html[html.index("r2 killed") - 200:html.index("r2 killed")]
    assert "color: #800000" in death or "color: #ff0000" in death  # bold red
    realloc = html[html.index("meet reassigned") - 200:html.index("meet reassigned")]
    assert "#800080" in realloc or "#ff00ff" in realloc  # magenta


def test_progress_bar_text():
    assert progress_bar(0, 0, width=4).plain == "[░░░░]   0%"
    assert progress_bar(3, 4, width=4).plain == "[███░]  75%"

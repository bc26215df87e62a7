"""The interactive live view, headless (Textual's run_test): every key, the layouts at 80x24 and
200x50, the map, stalls and the end of a run."""

from __future__ import annotations

from monitor.app import MonitorApp
from protocol.messages import RobotState, WorldState
from tests.monitor.appkit import FakeSource, drive, settle
from tests.monitor.test_view import W0, scene
from tests.monitor.statekit import Wire, task_event


def app_of(state=None, **kw) -> tuple[MonitorApp, FakeSource]:
    src = FakeSource(state or scene(), logs={"r2": [f"r2 log line {i}" for i in range(20)],
                                             "world": ["world: look started", "other line"]})
    return MonitorApp(src, **kw), src


def rows(text: str, first: str) -> list[str]:
    """Screen lines whose first cell (after the border) starts with `first`."""
    return [ln for ln in text.splitlines() if ln.lstrip("│ ").startswith(first)]


def test_80x24_shows_the_header_one_table_and_the_keys_within_80_columns():
    async def script(app, pilot):
        text = await settle(app, pilot)
        lines = text.splitlines()
        assert len(lines) == 24 and max(len(x) for x in lines) <= 80
        assert "muster · smoke" in lines[0] and "1/4 tasks" in text
        assert "╭─ tasks" in text and "╭─ robots" not in text
        assert lines[-1].startswith(" q quit  ? help")
        assert rows(text, "executing") and "look" in rows(text, "executing")[0]
    drive(app_of()[0], script)


def test_200x50_shows_every_table_side_by_side():
    async def script(app, pilot):
        text = await settle(app, pilot)
        for title in ("tasks", "robots", "coalitions", "events", "messages"):
            assert f"╭─ {title}" in text, title
        top = next(ln for ln in text.splitlines() if "╭─ tasks" in ln)
        assert "╭─ robots" in top  # the same line: side by side
        assert "why idle" in text and "note" in text  # the wide columns
    drive(app_of()[0], script, size=(200, 50))


def test_number_keys_switch_the_table_when_narrow():
    titles = ("tasks", "robots", "coalitions", "events", "messages")

    async def script(app, pilot):
        for key, title in (("2", "robots"), ("3", "coalitions"), ("4", "events"),
                           ("5", "messages"), ("1", "tasks")):
            await pilot.press(key)
            text = await settle(app, pilot)
            shown = [t for t in titles if f"╭─ {t}" in text]
            assert shown == [title], (key, shown)
            assert app.focused.id == ("rates" if title == "messages" else title)
    drive(app_of()[0], script)


def test_s_sorts_by_the_next_column_and_r_reverses():
    async def script(app, pilot):
        await pilot.press("s")  # by state (the table's own order is by state, then id)
        await pilot.press("s")  # by task id
        text = await settle(app, pilot)
        assert "tasks · by task ↓" in text
        order = [t for t in ("carry-can", "look", "meet", "push-box")
                 if any(t in ln for ln in text.splitlines())]
        positions = [text.index(t) for t in order]
        assert positions == sorted(positions)
        await pilot.press("r")
        text = await settle(app, pilot)
        assert "by task ↑" in text
        assert text.index("push-box") < text.index("carry-can")
    drive(app_of()[0], script)


def test_slash_filters_the_table_enter_keeps_it_and_escape_clears_it():
    async def script(app, pilot):
        await pilot.press("slash")
        await pilot.press(*"meet")
        text = await settle(app, pilot)
        assert "/meet (1)" in text
        assert "meet" in text and "carry-can" not in text and "push-box" not in text
        await pilot.press("enter")  # keeps the filter, back to the table
        text = await settle(app, pilot)
        assert "carry-can" not in text and app.focused.id == "tasks"
        await pilot.press("escape")
        text = await settle(app, pilot)
        assert "carry-can" in text and "/meet" not in text
    drive(app_of()[0], script)


def test_enter_on_a_robot_shows_its_details_and_the_tail_of_its_log():
    async def script(app, pilot):
        await pilot.press("2", "down", "enter")  # r1, then r2
        text = await settle(app, pilot)
        assert "r2  gripper" in text and "killed" in text
        assert "r2 log line 19" in text and "r2 log line 11" not in text  # the tail only
        await pilot.press("escape")
        text = await settle(app, pilot)
        assert "r2 log line 19" not in text
    drive(app_of()[0], script, size=(120, 40))


def test_enter_on_a_task_shows_its_coalition_its_events_and_the_world_log_about_it():
    async def script(app, pilot):
        await pilot.press("enter")  # the first row: look, executing
        text = await settle(app, pilot)
        assert "look  inspect, needs 1" in text and "coalition l1: leader r3" in text
        assert "world: look started" in text and "other line" not in text
        assert "look started by r3" in text  # from the feed
    drive(app_of()[0], script, size=(120, 40))


def test_m_shows_the_arena_map_with_the_robots_and_objects():
    async def script(app, pilot):
        await pilot.press("m")
        text = await settle(app, pilot)
        assert "╭─ arena" in text and "g gripper  s scout" in text
        assert "■" in text and "•" in text and "✖" in text  # box1, can1, dead r2
        assert "╭─ tasks" not in text  # narrow: the map takes the table's place
        await pilot.press("m")
        text = await settle(app, pilot)
        assert "╭─ arena" not in text and "╭─ tasks" in text
    drive(app_of()[0], script)


def test_p_pauses_the_tables_while_the_picture_keeps_up():
    state = scene()
    wire = Wire()

    async def script(app, pilot):
        await pilot.press("p")
        state.on_message(wire.env("world", task_event("look", "achieved", "r3", progress=1.0),
                                  13.0), W0 + 2.0)
        text = await settle(app, pilot)
        assert "PAUSED" in text and "1/4 tasks" in text  # the frame it paused on
        assert state.task_state("look") == "achieved"  # (the picture kept up)
        await pilot.press("p")
        text = await settle(app, pilot)
        assert "PAUSED" not in text and "2/4 tasks" in text
    drive(app_of(state)[0], script)


def test_question_mark_lists_the_keys():
    async def script(app, pilot):
        await pilot.press("question_mark")
        text = await settle(app, pilot)
        for key in ("1-5", "s / r", "/", "Enter", "Esc", "m", "p", "q, Ctrl-C"):
            assert key in text, key
        await pilot.press("escape")
        text = await settle(app, pilot)
        assert "q, Ctrl-C" not in text
    drive(app_of()[0], script)


def test_q_leaves_and_tells_the_source():
    app, src = app_of()

    async def script(app, pilot):
        await pilot.press("q")
        await pilot.pause()
    drive(app, script)
    assert src.left and app.return_value == ""


def test_the_end_of_the_run_is_shown_and_the_view_exits_with_it():
    app, src = app_of(linger=0.2)
    seen = []

    async def script(app, pilot):
        src.end = "run ended: achieved in 12.0 s"
        await pilot.wait_for_scheduled_animations()
        for _ in range(100):  # (the poll timer runs every 50 ms; at most 5 s)
            await pilot.pause(0.05)
            if app.ended:
                break
        seen.append(await settle(app, pilot))
        for _ in range(100):
            if app.return_value is not None:
                break
            await pilot.pause(0.05)
    drive(app, script)
    assert "run ended: achieved in 12.0 s" in seen[0]
    assert app.return_value == "run ended: achieved in 12.0 s"


def stalled_scene():
    """`look` executing by r3 since t=11 with no progress until t=200."""
    state = scene()
    wire = Wire()
    state.on_message(wire.env("world", WorldState(time=200.0, speed=5.0, robots=(
        RobotState(id="r3", x=5.0, y=8.0, theta=0.0, battery=100.0),)), 200.0), W0 + 40)
    return state


def test_a_task_without_progress_past_its_bound_is_marked_stalled():
    state = scene()
    wire = Wire()

    async def script(app, pilot):
        text = await settle(app, pilot)  # t=12: seen executing
        assert "stalled" not in text
        state.on_message(wire.env("world", WorldState(time=200.0, speed=5.0, robots=(
            RobotState(id="r3", x=5.0, y=8.0, theta=0.0, battery=100.0),)), 200.0), W0 + 40)
        text = await settle(app, pilot)
        assert "1 stalled" in text.splitlines()[1]
        line = rows(text, "stalled")
        assert line and "look" in line[0]
    drive(app_of(state)[0], script)

"""Optional tasks with a value, `serves` and `parties` (docs/missions.md): read, validated with
one line per problem, and written back unchanged."""

from __future__ import annotations

import pytest

from missions.dump import dumps_mission
from missions.errors import MissionError
from missions.loader import loads_mission

HEAD = """
[mission]
id = "opt"
[arena]
size = [10, 10]
[robot_types.bot]
capabilities = {work = 1.0}
[fleet]
bot = 2
"""


def task(tid: str, extra: str = "") -> str:
    return (f'[[tasks]]\nid = "{tid}"\ntype = "dwell"\nreqcap = ["work"]\nlocation = [5, 5]\n'
            f"duration = 2\n{extra}\n")


def test_fields_are_read_and_round_trip() -> None:
    m = loads_mission(HEAD + task("game", "optional = true") + task(
        "remind", 'optional = true\nvalue = 1.5\nserves = "game"\nparties = ["u1", "u2"]'))
    r = m.task_by_id["remind"]
    assert (r.optional, r.value, r.serves, r.parties) == (True, 1.5, "game", ("u1", "u2"))
    assert m.mandatory == ()
    assert loads_mission(dumps_mission(m)) == m


@pytest.mark.parametrize("tasks, said", [
    (task("a", "value = 2"), "tasks[0] (id 'a').value: only an optional task has a value"),
    (task("a", "optional = true\nvalue = -1"), "expected a value >= 0, got -1"),
    (task("a", 'optional = true\nserves = "zz"'), "unknown task 'zz'"),
    (task("a", 'serves = "b"') + task("b", "optional = true"), "only an optional task serves"),
    (task("a", "optional = true") + task("b", 'deps = ["a"]'),
     "depends on the optional task 'a', which may be skipped"),
    (task("a", 'optional = "yes"'), "tasks[0] (id 'a').optional: expected"),
    (task("a", "optional = true\nvalu = 1"), "valu"),
])
def test_bad_fields_are_one_line_each(tasks: str, said: str) -> None:
    with pytest.raises(MissionError) as err:
        loads_mission(HEAD + tasks, "bad.toml")
    assert said in str(err.value)

"""Malformed missions through the real CLI: exit 2, the field named on stderr, no traceback."""

from __future__ import annotations

import pytest

from missions_testkit import BASE, mutate, run_cli

PUSH = 'id = "push-box"\ntype = "push"\nreqcap = ["push"]\nreqno = 1\n'
MEET = 'reqno = 2\nlocation = [5, 5]\nduration = 3\n'

CASES = [
    ("toml-syntax", mutate('[arena]\nsize = [10, 10]', '[arena\nsize = [10, 10]'),
     ["line 5, column", "TOML syntax error"]),
    ("toml-duplicate-key", mutate('name = "base mission"', 'name = "a"\nname = "b"'),
     ["line 4", "TOML syntax error"]),
    ("unknown-top-key", BASE + "\n[extras]\nx = 1\n", ["extras", "unknown key 'extras'"]),
    ("unknown-task-key", mutate(PUSH, PUSH + "reqnum = 2\n"),
     ["tasks[0] (id 'push-box').reqnum", "did you mean 'reqno'"]),
    ("unknown-type-key", mutate("speed = 1.0\nforce = 25", "sped = 1.0\nforce = 25"),
     ["robot_types.gripper.sped", "did you mean 'speed'"]),
    ("wrong-type-reqno", mutate('reqno = 1\nobject = "box1"', 'reqno = "one"\nobject = "box1"'),
     ["tasks[0] (id 'push-box').reqno", "expected an integer, got string 'one'"]),
    ("wrong-type-pos", mutate("pos = [4, 6]", 'pos = "here"'),
     ["boxes[0] (id 'box1').pos", "expected a point [x, y]"]),
    ("missing-mission-id", mutate('id = "base"\n', ''), ["mission.id", "missing required field"]),
    ("missing-task-type", mutate('type = "push"\n', ''),
     ["tasks[0] (id 'push-box').type", "missing required field"]),
    ("missing-roles", mutate('reqcap = ["grip"]\nobject = "can1"', 'object = "can1"'),
     ["tasks[1] (id 'carry-can').roles", "reqcap"]),
    ("roles-and-reqcap", mutate('reqcap = ["grip"]', 'reqcap = ["grip"]\nroles = [{caps = ["grip"]}]'),
     ["tasks[1] (id 'carry-can').roles", "not both"]),
    ("unknown-task-type", mutate('type = "dwell"', 'type = "fly"'),
     ["tasks[3] (id 'meet').type", "unknown task type 'fly'"]),
    ("invalid-mission-id", mutate('id = "base"', 'id = "bad id/x"'), ["mission.id", "expected an id"]),
    ("duplicate-task", mutate('id = "carry-can"', 'id = "push-box"'),
     ["tasks[1] (id 'push-box').id", "duplicate id 'push-box'"]),
    ("duplicate-zone", mutate('{id = "home"', '{id = "goal"'),
     ["arena.zones[1] (id 'goal').id", "duplicate id 'goal'"]),
    ("duplicate-charger", mutate('rate = 10}]', 'rate = 10}, {id = "dock", pos = [2, 9]}]'),
     ["arena.chargers[1] (id 'dock').id", "duplicate id 'dock'"]),
    ("duplicate-box", BASE + '\n[[boxes]]\nid = "box1"\npos = [1, 5]\nmass = 1\n',
     ["boxes[1] (id 'box1').id", "duplicate id 'box1'"]),
    ("duplicate-item", BASE + '\n[[items]]\nid = "can1"\npos = [1, 5]\n',
     ["items[1] (id 'can1').id", "duplicate id 'can1'"]),
    ("duplicate-robot", mutate("gripper = 2\nscout = 1",
                               '[[fleet.robots]]\nid = "a"\ntype = "gripper"\n'
                               '[[fleet.robots]]\nid = "a"\ntype = "scout"\n'
                               '[[fleet.robots]]\nid = "b"\ntype = "gripper"'),
     ["fleet.robots[1] (id 'a').id", "duplicate id 'a'"]),
    ("unknown-dependency", mutate('deps = ["push-box"]', 'deps = ["ghost"]'),
     ["tasks[2] (id 'look').deps", "unknown dependency 'ghost'"]),
    ("dependency-cycle", mutate(PUSH, PUSH + 'deps = ["meet"]\n'),
     ["tasks[0] (id 'push-box').deps", "dependency cycle: push-box -> meet -> look -> push-box"]),
    ("self-dependency", mutate('deps = ["push-box"]', 'deps = ["look"]'),
     ["tasks[2] (id 'look').deps", "depends on itself"]),
    ("missing-capability", mutate('reqcap = ["camera"]', 'reqcap = ["lidar"]'),
     ["tasks[2] (id 'look').reqcap", "no robot in the fleet has capability 'lidar'"]),
    ("caps-not-together", mutate('reqcap = ["camera"]', 'reqcap = ["camera", "grip"]'),
     ["tasks[2] (id 'look').reqcap", "no robot in the fleet has all of"]),
    ("reqno-too-large", mutate(MEET, MEET.replace("reqno = 2", "reqno = 5")),
     ["tasks[3] (id 'meet').reqno", "needs 5 robots"]),
    ("multi-role-matching", mutate('reqcap = []\n' + MEET,
                                   'roles = [{caps = ["push"], count = 2}, {caps = ["grip"], count = 2}]\n'
                                   'location = [5, 5]\nduration = 3\n'),
     ["tasks[3] (id 'meet').roles", "needs 4 robots in total", "at most 3"]),
    ("dwell-zero-duration", mutate("duration = 3", "duration = 0"),
     ["tasks[3] (id 'meet').duration", "duration > 0"]),
    ("negative-duration", mutate("duration = 1", "duration = -1"),
     ["tasks[2] (id 'look').duration", "expected a duration >= 0"]),
    ("rating-out-of-range", mutate("grip = 1.0", "grip = 1.5"),
     ["robot_types.gripper.capabilities.grip", "rating in [0, 1]"]),
    ("speed-zero", mutate("speed = 1.0\nforce = 25", "speed = 0\nforce = 25"),
     ["robot_types.gripper.speed", "expected a positive number"]),
    ("force-negative", mutate("force = 15", "force = -15"),
     ["robot_types.scout.force", "expected a positive number"]),
    ("battery-capacity", mutate("force = 25", "force = 25\nbattery = {capacity = 0}"),
     ["robot_types.gripper.battery.capacity", "positive capacity"]),
    ("box-outside-arena", mutate("pos = [4, 6]", "pos = [40, 6]"),
     ["boxes[0] (id 'box1').pos", "outside the arena"]),
    ("point-outside-arena", mutate("points = [[5, 8], [2, 8]]", "points = [[5, 8], [2, 18]]"),
     ["tasks[2] (id 'look').points[1]", "outside the arena"]),
    ("unknown-box", mutate('object = "box1"', 'object = "nobox"'),
     ["tasks[0] (id 'push-box').object", "unknown box 'nobox'"]),
    ("carry-a-box", mutate('object = "can1"', 'object = "box1"'),
     ["tasks[1] (id 'carry-can').object", "unknown item 'box1'"]),
    ("push-without-zone", mutate('object = "box1"\ntarget = "goal"\n', 'object = "box1"\n'),
     ["tasks[0] (id 'push-box').target", "needs target"]),
    ("inspect-without-points", mutate("points = [[5, 8], [2, 8]]\n", ""),
     ["tasks[2] (id 'look').points", "needs points"]),
    ("recharge-unknown-charger", BASE + '\n[[tasks]]\nid = "charge"\ntype = "recharge"\n'
                                        'reqcap = []\ntarget = "plug"\n',
     ["tasks[4] (id 'charge').target", "unknown charger 'plug'"]),
    ("board-one-role", BASE + '\n[[tasks]]\nid = "ride"\ntype = "board"\nreqcap = ["grip"]\n'
                              'target = "goal"\n',
     ["tasks[4] (id 'ride').roles", "exactly two roles"]),
    ("window-reversed", mutate("duration = 3", "duration = 3\nwindow = [20, 10]"),
     ["tasks[3] (id 'meet').window", "earliest 20 is after latest 10"]),
    ("time-limit-zero", mutate("duration = 3", "duration = 3\ntime_limit = 0"),
     ["tasks[3] (id 'meet').time_limit", "time limit > 0"]),
    ("fleet-unknown-type", mutate("scout = 1", "scout = 1\ndrone = 2"),
     ["fleet.drone", "unknown robot type 'drone'"]),
    ("fleet-start-zone", mutate("scout = 1", 'scout = 1\nstart = "garage"'),
     ["fleet.start", "unknown zone 'garage'"]),
    ("box-too-heavy", mutate("mass = 2", "mass = 20"),
     ["tasks[0] (id 'push-box').reqno", "box 'box1' needs 98.1 N"]),
    ("field-unused-by-type", mutate("duration = 3", 'duration = 3\nobject = "box1"'),
     ["tasks[3] (id 'meet').object", "'object' is not used by dwell tasks"]),
    ("zone-inverted", mutate("[0, 0, 2, 2]", "[2, 2, 0, 0]"),
     ["arena.zones[1] (id 'home').rect", "xmin < xmax"]),
]


@pytest.mark.parametrize("text,expected", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_validate_rejects(tmp_path, text: str, expected: list[str]) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    proc = run_cli("mission", "validate", str(path))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert lines and all(line.startswith(f"muster: error: {path}: ") for line in lines), lines
    for fragment in expected:
        assert fragment in proc.stderr, (fragment, proc.stderr)


def test_every_problem_is_reported_at_once(tmp_path) -> None:
    text = mutate("grip = 1.0", "grip = 1.5", 'deps = ["push-box"]', 'deps = ["ghost"]',
                  "duration = 3", "duration = 0", "pos = [4, 6]", "pos = [40, 6]")
    path = tmp_path / "many.toml"
    path.write_text(text + "\n[bogus]\n", encoding="utf-8")
    proc = run_cli("mission", "validate", str(path))
    assert proc.returncode == 2
    for fragment in ("robot_types.gripper.capabilities.grip", "unknown dependency 'ghost'",
                     "tasks[3] (id 'meet').duration", "boxes[0] (id 'box1').pos",
                     "unknown key 'bogus'"):
        assert fragment in proc.stderr
    assert len(proc.stderr.splitlines()) == 5


@pytest.mark.parametrize("target,message", [
    ("missing.toml", "no such file"), (".", "is a directory"), ("binary.toml", "not UTF-8")])
def test_unreadable_files(tmp_path, target: str, message: str) -> None:
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00garbage")
    proc = run_cli("mission", "validate", str(tmp_path / target))
    assert proc.returncode == 2
    assert message in proc.stderr and proc.stderr.startswith("muster: error: ")
    assert "Traceback" not in proc.stderr

"""Every mission of the library validates, round-trips through TOML, and says what it claims."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from missions.dump import dumps_mission
from missions.fleet import fleet_counts, with_fleet_size
from missions.loader import load_mission, loads_mission
from missions.validate_tasks import GRAVITY
from missions_testkit import ROOT, run_cli

LIBRARY = sorted((ROOT / "missions").glob("*.toml"))
NAMES = {p.stem for p in LIBRARY}


def test_library_is_complete() -> None:
    assert {"warehouse", "push-carry-inspect", "heavy-boxes", "heterogeneous", "smoke"} <= NAMES


@pytest.mark.parametrize("path", LIBRARY, ids=[p.stem for p in LIBRARY])
def test_library_mission_validates_and_round_trips(path: Path) -> None:
    m = load_mission(path)
    assert m.id == path.stem
    again = loads_mission(dumps_mission(m))
    assert replace(again, source="") == replace(m, source="")


def test_library_through_cli() -> None:
    for path in LIBRARY:
        proc = run_cli("mission", "validate", str(path.relative_to(ROOT)))
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.startswith("OK ") and proc.stdout.count("\n") == 1


def _m(name: str):
    return load_mission(ROOT / "missions" / f"{name}.toml")


def test_warehouse_is_fig1_pickup_and_delivery() -> None:
    m = _m("warehouse")
    assert len(m.tasks) == len(m.items) == 20
    assert {t.type for t in m.tasks} == {"carry"} and {t.target for t in m.tasks} == {"centre"}
    assert all(t.reqcap == ("grip",) and t.reqno == 1 for t in m.tasks)
    assert m.arena.zone("centre").rect.center == (m.arena.width / 2, m.arena.height / 2)
    assert fleet_counts(with_fleet_size(m, 8)) == {"gripper": 8}  # `make demo`


def test_push_carry_inspect_is_fig3_4() -> None:
    m = _m("push-carry-inspect")
    assert len(m.robots) == 3 and all(t.reqno == 1 for t in m.tasks)
    types = [t.type for t in m.tasks]
    assert types.count("push") == 1 and types.count("carry") == 1 and "inspect" in types
    pushers = [r for r in m.robots if m.robot_type(r.id).has("push")]
    grippers = [r for r in m.robots if m.robot_type(r.id).has("grip")]
    cameras = [r for r in m.robots if m.robot_type(r.id).has("camera")]
    assert len(pushers) == 3 and 0 < len(grippers) < 3 and 0 < len(cameras) < 3
    carry = next(t for t in m.tasks if t.type == "carry")
    assert "push-box" in carry.deps
    inspections = [t for t in m.tasks if t.type == "inspect"]
    assert all(t.reqcap == ("camera",) and t.deps for t in inspections)


def test_heavy_boxes_need_coalitions_of_their_reqno() -> None:
    m = _m("heavy-boxes")
    pushes = [t for t in m.tasks if t.type == "push"]
    forces = sorted((m.robot_type(r.id).force for r in m.robots
                     if m.robot_type(r.id).has("push")), reverse=True)
    assert {t.reqno for t in pushes} >= {2, 3}
    for t in pushes:
        box = m.box(t.object)
        need = box.mass * GRAVITY * box.friction
        assert sum(forces[: t.reqno]) >= need  # the coalition can move it
        assert sum(forces[: t.reqno - 1]) < need  # one robot fewer cannot


def test_heterogeneous_has_table2_ratings_and_boarding() -> None:
    m = _m("heterogeneous")
    wheeled, humanoid = m.robot_types["wheeled"].capabilities, m.robot_types["humanoid"].capabilities
    assert wheeled == {"locomotion": 0.7, "perception": 0.0, "transportation": 0.9,
                       "communication": 1.0}
    assert humanoid == {"locomotion": 0.4, "perception": 0.7, "transportation": 0.0,
                        "communication": 1.0}
    board = next(t for t in m.tasks if t.type == "board")
    carrier, rider = board.roles
    assert m.robot_types["wheeled"].has_all(carrier.caps)
    assert not m.robot_types["humanoid"].has_all(carrier.caps)
    assert m.robot_types["humanoid"].has_all(rider.caps)
    assert not m.robot_types["wheeled"].has_all(rider.caps)
    assert any(len(t.reqcap) >= 2 for t in m.tasks)  # tasks needing several abilities
    assert len(m.robot_types) >= 3


def test_smoke_is_small() -> None:
    m = _m("smoke")
    assert 3 <= len(m.tasks) <= 4 and len(m.robots) == 3
    assert max(m.arena.width, m.arena.height) <= 10

"""muster sim end to end on small missions: achievement, determinism, kills, invariants."""

from __future__ import annotations

from agent.strategies import BUILTIN
from pathlib import Path

import pytest

from agent.strategy import CoreConfig
from missions.loader import load_mission
from missions.psplib import DATA_DIR, parse_sm, to_mission
from monitor.invariants import check
from muster.planned_schedule import with_schedule
from muster.sim.engine import SimOptions, simulate

ROOT = Path(__file__).resolve().parents[2]
J30 = DATA_DIR / "j30"
FAST = CoreConfig(status_period=0)


def psplib(name: str):
    return to_mission(parse_sm(J30 / f"{name}.sm"))


@pytest.mark.parametrize("strategy", list(BUILTIN))
def test_smoke_mission_is_achieved(strategy, tmp_path):
    m = load_mission(ROOT / "missions/smoke.toml")
    # (planned follows muster solve's schedule: solved first, as muster sim does)
    opts = with_schedule(strategy, None, m, tmp_path / "schedule.json", 20.0)
    r = simulate(m, SimOptions(strategy=strategy, strategy_options=opts))
    assert r.achieved, r.tasks
    assert check(r.events, m) == []


def test_dptss_reaches_the_optimum_on_j301_1():
    r = simulate(psplib("j301_1"), SimOptions(config=FAST))
    assert r.achieved
    assert r.makespan == pytest.approx(43.0)  # j30opt.sm: (1, 1) -> 43


def test_same_seed_same_event_log():
    m = psplib("j301_2")
    opts = SimOptions(seed=7, latency=(0.0, 0.01), duplicate=0.05, reorder=0.05,
                      duration_noise=0.2, config=FAST)
    a, b = simulate(m, opts), simulate(m, opts)
    assert a.events == b.events
    assert a.makespan == b.makespan


def test_kills_are_survived_and_invariants_hold():
    m = psplib("j301_1")
    r = simulate(m, SimOptions(kills=(("r1", 5.0), ("r20", 12.0)), config=FAST))
    assert r.achieved
    assert [k["robot"] for k in r.killed] == ["r1", "r20"]
    assert check(r.events, m) == []


def test_the_collector_runs_less_often_during_a_run_and_as_before_after(monkeypatch):
    import gc

    from agent.core import DecisionCore
    from muster.sim import engine

    seen: list[tuple[int, int, int]] = []
    original = DecisionCore.handle_many

    def spy(self, events):
        seen.append(gc.get_threshold())
        return original(self, events)

    monkeypatch.setattr(DecisionCore, "handle_many", spy)
    before = gc.get_threshold()
    r = simulate(load_mission(ROOT / "missions/smoke.toml"), SimOptions(config=FAST))
    assert r.achieved
    assert seen and all(t[0] == engine.GC_GEN0_THRESHOLD for t in seen)
    assert gc.get_threshold() == before


def test_a_push_sent_again_with_a_new_goal_does_not_stop_the_box():
    """The push controller re-targets a box that stood still; this world pushes every box to
    its task's end anyway, and stopping and restarting it told every core the box moved (the
    decisions that followed changed a makespan by 11 %)."""
    from missions.model import Box, Rect, Task, Zone
    from muster.sim.kinematic import KinematicWorld
    from protocol.messages import Command
    from tests.world.builders import PUSHER, mission, role

    m = mission([("r1", PUSHER, (7.4, 5.5))], boxes=[Box("b", (8.0, 5.5), (0.6, 0.6), 1.0, 0.5)],
                zones=[Zone("z", Rect(10.0, 4.0, 14.0, 7.0))], size=(20.0, 14.0),
                tasks=[Task("p", "push", (role("push"),), object="b", target="z")])

    def achieved_at(again: bool) -> float:
        w = KinematicWorld(m)
        w.apply(Command(robot="r1", kind="push", task="p", target="b", x=12.0, y=5.5))
        if again:
            w.advance(1.0)
            w.drain(), w.drain_objects()
            w.apply(Command(robot="r1", kind="push", task="p", target="b", x=12.5, y=6.0))
            assert w.drain() == ([], []) and w.drain_objects() == []  # no news for anyone
        while not w.tasks["p"].achieved and w.next_time() is not None:
            w.advance(w.next_time())
        assert w.tasks["p"].achieved
        return w.now

    assert achieved_at(True) == achieved_at(False)


def test_a_carry_let_go_of_outside_its_zone_is_reported_with_nobody_on_it():
    """As the pymunk world reports any change of the robots on a task: a carrier that gave up
    and let go left the carry believed worked by it for ever, and nobody took it again."""
    from missions.model import Item, Rect, Task, Zone
    from muster.sim.kinematic import KinematicWorld
    from protocol.messages import Command
    from tests.world.builders import GRIPPER, mission, role

    m = mission([("r1", GRIPPER, (2.0, 2.0)), ("r2", GRIPPER, (2.0, 2.2))],
                items=[Item("it", (2.3, 2.0))], zones=[Zone("z", Rect(10.0, 4.0, 14.0, 7.0))],
                size=(20.0, 14.0),
                tasks=[Task("c", "carry", (role("gripper"),), object="it", target="z")])
    w = KinematicWorld(m)
    w.apply(Command(robot="r1", kind="grip", task="c", target="it"))
    w.apply(Command(robot="r1", kind="release", task="c", target="it"))
    w.apply(Command(robot="r2", kind="grip", task="c", target="it"))
    events, _ = w.drain()
    assert [(e.state, e.robots) for e in events if e.task == "c"] == [
        ("started", ("r1",)), ("progress", ()), ("progress", ("r2",))]

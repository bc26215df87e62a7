"""Two worlds with one seed and one command stream stay identical step by step."""

from __future__ import annotations

from tests.world.scenario import all_types_mission, script
from world import WorldSim


def twin_run(seed: int, seconds: float) -> tuple[WorldSim, WorldSim]:
    a, b = WorldSim(all_types_mission(), seed=seed), WorldSim(all_types_mission(), seed=seed)
    steps = script()
    a.apply_all(steps[0][1])
    b.apply_all(steps[0][1])
    k = 1
    while a.time < seconds:
        a.step()
        b.step()
        assert a.state() == b.state(), f"diverged at t={a.time:.4f}"
        assert a.drain_task_events() == b.drain_task_events(), f"events differ at t={a.time:.4f}"
        # One command stream: sent to both when the condition holds in world A.
        if a.steps % 4 == 0 and k < len(steps) and steps[k][0](a):
            a.apply_all(steps[k][1])
            b.apply_all(steps[k][1])
            k += 1
    return a, b


def test_same_seed_same_commands_identical_step_by_step():
    a, b = twin_run(11, 45.0)
    assert a.tasks.achieved("push") and a.tasks.achieved("look")  # the stream did real work
    assert a.snapshot() == b.snapshot()
    assert a.bodies.robots["p1"].odometer == b.bodies.robots["p1"].odometer


def test_a_world_built_later_matches_too():
    # No hidden global state carries over from one world to the next in one process.
    a, _ = twin_run(11, 5.0)
    c, _ = twin_run(11, 5.0)
    assert a.state() == c.state()

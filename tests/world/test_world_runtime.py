"""The world runtime over the in-memory bus: commands in, states and task events out, pacing."""

from __future__ import annotations

import math

import pytest

from missions.model import Box, Rect, Task, Zone
from protocol.codec import encode, make_envelope
from protocol.memory_bus import MemoryNetwork
from protocol.messages import Command, Fault, Snapshot, TaskEvent, WorldState
from tests.world.builders import PUSHER, mission, role
from world import WorldSim
from world.runtime import STATE_PERIOD, STATE_WALL_PERIOD, WorldRuntime
from world.telemetry import POSE_PERIOD

pytestmark = pytest.mark.timeout(60)


class FakeClock:
    def __init__(self, step: float = 0.0):
        self.t, self.step = 0.0, step

    def __call__(self) -> float:
        self.t += self.step
        return self.t


def setup(speed: float = 1.0, clock=None):
    m = mission([("r1", PUSHER, (2.0, 6.0)), ("r2", PUSHER, (2.0, 8.0))],
                boxes=[Box("b", (5.0, 6.0), mass=1.0)], zones=[Zone("z", Rect(9, 5, 11, 7))],
                tasks=[Task("p", "push", (role("push"),), object="b", target="z")], mid="rt")
    net = MemoryNetwork(seed=1)
    wbus, r1, mon = net.bus("world", "rt"), net.bus("r1", "rt"), net.bus("mon", "rt")
    rt = WorldRuntime(WorldSim(m, seed=1), wbus, speed=speed, clock=clock or FakeClock())
    got: dict[str, list] = {"state": [], "task": [], "alive": []}
    mon.subscribe(mon.keys.world_state(), lambda k, e: got["state"].append(e))
    mon.subscribe(mon.keys.family_all("task"), lambda k, e: got["task"].append(e))
    mon.watch_liveliness(lambda node, alive: got["alive"].append((node, alive)))
    rt.setup()
    return net, rt, r1, mon, got


def test_setup_declares_the_token_last_and_answers_snapshots():
    net, rt, r1, mon, got = setup()
    net.flush()
    mon.poll()
    assert ("world", True) in got["alive"]
    replies = mon.get(mon.keys.snapshot("world"))
    assert len(replies) == 1 and isinstance(replies[0].body, Snapshot)
    snap = replies[0].body
    assert snap.role == "world" and [b.task for b in snap.tasks] == ["p"]
    assert snap.tasks[0].state == "pending"


def test_commands_drive_the_body_and_events_come_out_in_order():
    net, rt, r1, mon, got = setup()
    r1.publish(Command(robot="r1", kind="push", task="p", target="b", x=10.0, y=6.0))
    net.flush()
    rt.run_until(30.0)
    while not rt.sim.tasks.achieved("p") and rt.sim.time < 60.0:
        rt.run_until(rt.sim.time + 1.0)
    net.flush()
    mon.poll()
    events = [e.body for e in got["task"]]
    assert all(isinstance(b, TaskEvent) for b in events)
    states = [b.state for b in events]
    assert states[0] == "started" and states[-1] == "achieved" and states.count("achieved") == 1
    assert all(e.sender == "world" for e in got["task"])
    assert rt.stats.commands == 1 and rt.stats.refused == 0
    # world/state every max(STATE_PERIOD sim s, STATE_WALL_PERIOD wall s), with the sim time
    # in the envelope and the body.
    states = [e.body for e in got["state"]]
    assert all(isinstance(s, WorldState) for s in states)
    expected = rt.sim.time / max(STATE_PERIOD, STATE_WALL_PERIOD * rt.speed)
    assert expected - 2 <= len(states) <= expected + 2
    assert got["state"][-1].sim_time == states[-1].time
    snap = mon.get(mon.keys.snapshot("world"))[0].body
    assert snap.tasks[0].state == "achieved" and snap.tasks[0].end > 0


def test_a_command_for_another_robot_is_not_obeyed():
    net, rt, r1, mon, got = setup()
    # r1 signs a command for r2: the key (cmd/r2) and the sender (r1) disagree.
    r1.publish(Command(robot="r2", kind="goto", x=8.0, y=8.0))
    net.flush()
    rt.run_until(3.0)
    assert rt.stats.commands == 0
    assert rt.bus.stats.rejected
    assert rt.sim.bodies.robots["r2"].last_pos == (2.0, 8.0)


def test_commands_held_back_for_another_coalition_are_counted_apart():
    net, rt, r1, mon, got = setup()
    r2 = net.bus("r2", "rt")
    r1.publish(Command(robot="r1", kind="push", task="p", target="b", x=10.0, y=6.0,
                       coalition="p.r1.1", members=("r1",)))
    net.flush()
    rt.run_until(0.5)
    r2.publish(Command(robot="r2", kind="push", task="p", target="b", x=10.0, y=6.0,
                       coalition="p.r2.1", members=("r2",)))
    r2.publish(Command(robot="r2", kind="grip", target="nothing"))  # refused, not held
    net.flush()
    rt.run_until(1.0)
    assert (rt.stats.refused, rt.stats.held) == (2, 1)


def test_faults_arrive_on_the_fault_keys():
    net, rt, r1, mon, got = setup()
    launcher = net.bus("launcher", "rt")
    launcher.publish(Fault(kind="drain", target="r2", value=100.0))
    net.flush()
    rt.run_until(0.2)
    assert rt.stats.faults == 1
    assert rt.sim.bodies.robots["r2"].battery == PUSHER.battery.capacity - 100.0


def test_run_paces_sim_time_at_speed_and_stops():
    clock = FakeClock(step=0.001)  # every clock read advances the wall clock 1 ms
    net, rt, r1, mon, got = setup(speed=4.0, clock=clock)
    rt.frame_every = 0.5
    rt.on_frame = lambda sim: rt.stop() if sim.time >= 3.0 else None
    rt.run()
    wall = clock.t
    assert 3.0 <= rt.sim.time <= 3.6
    assert abs(rt.sim.time / wall - 4.0) < 0.5  # sim seconds per wall second ~ speed
    assert rt.stats.dropped_sim_time == 0.0


def test_a_host_too_slow_drops_the_backlog_and_reports_its_real_speed():
    clock = FakeClock(step=0.05)  # each read: 50 ms of wall time, so 20x is impossible
    net, rt, r1, mon, got = setup(speed=20.0, clock=clock)
    rt.frame_every = 0.5
    rt.on_frame = lambda sim: rt.stop() if sim.time >= 6.0 else None
    rt.run()
    assert rt.stats.dropped_sim_time > 0.0
    net.flush()
    mon.poll()
    last = got["state"][-1].body
    assert last.speed < 20.0


def test_a_late_copy_of_an_older_command_does_not_undo_a_newer_one():
    net, rt, r1, mon, got = setup()
    net.flush()
    rt.bus.poll()
    goto = Command(robot="r1", kind="goto", x=4.0, y=2.0)
    r1.publish(Command(robot="r1", kind="stop"), sim_time=1.0)
    r1.publish(goto, sim_time=2.0)
    net.flush()
    rt.bus.poll()
    assert rt.stats.commands == 2
    # the network delivers the first command again, after the second
    key = mon.keys.cmd("r1")

    net.inject(key, encode(make_envelope("r1", 1, Command(robot="r1", kind="stop"), 1.0)))
    net.flush()
    rt.bus.poll()
    assert rt.stats.stale == 1 and rt.stats.commands == 2
    # a restarted agent counts from 1 again, but later: obeyed
    net.inject(key, encode(make_envelope("r1", 1, Command(robot="r1", kind="stop"), 3.0)))
    net.flush()
    rt.bus.poll()
    assert rt.stats.commands == 3


def test_a_robot_whose_agent_dies_lets_go_and_stops():
    from missions.model import Item
    from tests.world.builders import GRIPPER
    m = mission([("g1", GRIPPER, (5.6, 6.0)), ("g2", GRIPPER, (2.0, 8.0))],
                items=[Item("it", (6.0, 6.0))], zones=[Zone("dock", Rect(14.0, 5.0, 16.0, 7.0))],
                tasks=[Task("c1", "carry", (role("gripper"),), object="it", target="dock")],
                mid="rt")
    net = MemoryNetwork(seed=1)
    rt = WorldRuntime(WorldSim(m, seed=1), net.bus("world", "rt"), clock=FakeClock())
    rt.setup()
    g1 = net.bus("g1", "rt")
    g1.declare_token()
    net.flush()
    rt.run_until(0.1)
    assert rt.sim.apply(Command(robot="g1", kind="grip", task="c1", target="it"))
    assert rt.sim.apply(Command(robot="g1", kind="goto", task="c1", x=15.0, y=6.0))
    rt.run_until(2.0)
    assert rt.sim.bodies.robots["g1"].carrying == "it"
    net.kill("g1")  # the agent process is gone: its token vanishes
    net.flush()
    rt.run_until(2.5)
    body = rt.sim.bodies.robots["g1"]
    assert body.carrying == "" or body.carrying is None
    assert rt.sim.bodies.items["it"].held_by in ("", None)
    at = body.last_pos
    rt.run_until(5.0)
    assert math.dist(at, rt.sim.bodies.robots["g1"].last_pos) < 0.1  # it stopped there
    # ... and left the floor: g2 drives through where it stands to pick the item up
    item = rt.sim.bodies.items["it"].body.position
    assert rt.sim.apply(Command(robot="g2", kind="goto", task="c1", x=at[0], y=at[1]))
    rt.run_until(20.0)
    assert math.dist(rt.sim.bodies.robots["g2"].last_pos, at) < 0.3
    assert rt.sim.apply(Command(robot="g2", kind="grip", task="c1", target="it")), item
    # a revived agent gets its body back, solid
    net.bus("g1", "rt").declare_token()
    net.flush()
    rt.run_until(20.5)
    assert not rt.sim.bodies.robots["g1"].retired


def test_bodies_keep_their_rate_when_world_state_is_bounded_in_wall_time():
    net, rt, r1, mon, got = setup(speed=10.0)
    bodies = []
    mon.subscribe(mon.keys.world_body("r1"), lambda k, env: bodies.append(env.body))
    r1.publish(Command(robot="r1", kind="goto", x=8.0, y=6.0))
    net.flush()
    rt.run_until(5.0)
    net.flush()
    mon.poll()
    # At x10, world/state every 1 sim s (0.1 wall s); r1's moving body every POSE_PERIOD sim s.
    assert len(got["state"]) <= 5.0 / (STATE_WALL_PERIOD * 10.0) + 2
    assert len(bodies) >= round(5.0 / POSE_PERIOD) - 1

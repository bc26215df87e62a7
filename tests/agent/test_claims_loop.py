"""Closed loop of two decision cores and the physical world whose link to each other is starved:
both award themselves the same task. The world lets only one coalition work it (world.claims),
the other robot's agent hears so from the world and yields, and the task is done once.

(On a busy 2-core machine with 30 agents, two robots self-awarded t31 1.8 s apart, heard of each
other only after both had started, and the task was worked by both for 3 s.)"""

from __future__ import annotations

from agent.bodyfeed import BodyFeed
from agent.core import DecisionCore
from agent.events import BodyUpdate, PeerJoined, PeerMessage, Publish, Start, Tick, WorldTask
from missions.model import Item, Rect, Task, Zone
from protocol.messages import Command
from tests.world.builders import GRIPPER, mission, role
from world import WorldSim

from agent_kit import QUIET

DT = 0.1


def two_grippers_one_carry():
    """g1 and g2 far from each other, equally far from the item of the one carry c1."""
    return mission([("g1", GRIPPER, (4.0, 3.0)), ("g2", GRIPPER, (4.0, 9.0))],
                   items=[Item("it", (8.0, 6.0))],
                   zones=[Zone("dock", Rect(14.0, 5.0, 16.0, 7.0))],
                   tasks=[Task("c1", "carry", (role("gripper"),), object="it", target="dock")])


def run(cut_until: float, horizon: float = 60.0) -> tuple[WorldSim, list[set[str]], dict, set]:
    """Two robots that cannot hear each other (not even each other's liveliness) until
    `cut_until` (sim s): each plans alone and awards itself the task. Returns the world, the
    coalitions seen on the task at each step, the cores, and the coalitions commands named."""
    m = two_grippers_one_carry()
    sim = WorldSim(m, seed=1)
    cores = {r: DecisionCore(m, r, "dptss", QUIET) for r in ("g1", "g2")}
    feeds = {r: BodyFeed(r) for r in cores}
    held: list[tuple[str, str, object]] = []  # (to, from, body) while the link is starved
    inbox: dict[str, list] = {r: [Start(0.0)] for r in cores}
    seen: list[set[str]] = []
    named: set[str] = set()
    t, done, joined = 0.0, 0.0, False
    while t < horizon and not (done and t > done + 1.0):  # (1 s more: the news reaches all)
        done = done or (t if sim.tasks.achieved("c1") else 0.0)
        for r, core in cores.items():
            for a in core.handle_many(inbox[r] + [Tick(t)]):
                if not isinstance(a, Publish):
                    continue
                if isinstance(a.body, Command):
                    sim.apply(a.body)
                    named.add(a.body.coalition)
                else:
                    held += [(o, r, a.body) for o in cores if o != r]
            inbox[r] = []
        sim.advance(DT)
        t += DT
        for ev in sim.drain_task_events():
            for r in cores:
                inbox[r].append(WorldTask(t, ev, at=t))
        for rs in sim.state().robots:
            up = feeds[rs.id].update(rs, t)
            if up is not None:
                inbox[rs.id].append(up)
        if t >= cut_until:
            if not joined:
                joined = True
                for r in cores:
                    inbox[r] += [PeerJoined(t, o) for o in cores if o != r]
            for to, frm, body in held:
                inbox[to].append(PeerMessage(t, frm, body))
            held = []
        seen.append({rb.coalition for rb in sim.bodies.robots.values() if rb.task == "c1"})
    return sim, seen, cores, named


def test_two_self_awards_of_one_task_never_work_it_together():
    sim, seen, _, named = run(cut_until=30.0)
    # both did award themselves the task (the starved link hid each from the other) ...
    assert {c.split(".")[1] for c in named if c} == {"g1", "g2"}
    # ... but the world never had two coalitions on it, and it was done once
    assert max(len(s) for s in seen) == 1
    assert sim.tasks.achieved("c1")
    assert sim.rejected["goto"] + sim.rejected["grip"] >= 1


def test_the_refused_robot_yields_to_the_one_the_world_sees_working():
    sim, _, cores, _ = run(cut_until=1e9)  # they never hear each other: only the world speaks
    assert sim.tasks.achieved("c1")
    for core in cores.values():
        assert core.b.achieved("c1")
        assert not [c for c in core.b.coalitions.values() if c.live]


def test_a_robot_whose_command_was_refused_asks_again_once_the_task_is_free():
    """g2's goto is refused while g1 holds the task; g1 lets go (stop); g2's core sees its body
    still off the task and commands it again (RESEND_AFTER later), and this time it is adopted."""
    m = two_grippers_one_carry()
    sim = WorldSim(m, seed=1)
    assert sim.apply(Command(robot="g1", kind="goto", task="c1", x=8.0, y=6.0,
                             coalition="c1.g1.1", members=("g1",)))
    core = DecisionCore(m, "g2", "dptss", QUIET)  # alone: it awards itself at once
    feed = BodyFeed("g2")
    out = core.handle_many([Start(0.0)])
    cmds = [a.body for a in out if isinstance(a, Publish) and isinstance(a.body, Command)]
    assert cmds and cmds[0].coalition.startswith("c1.g2") and cmds[0].members == ("g2",)
    assert not sim.apply(cmds[0])
    assert sim.apply(Command(robot="g1", kind="stop", task="c1"))
    t, resent = 0.0, []
    while t < 5.0 and not resent:
        sim.advance(DT)
        t += DT
        rs = next(r for r in sim.state().robots if r.id == "g2")
        up = feed.update(rs, t) or BodyUpdate(t, rs.x, rs.y, rs.battery, task=rs.task)
        resent = [a.body for a in core.handle_many([up]) if isinstance(a, Publish)
                  and isinstance(a.body, Command) and a.body.task == "c1"]
    assert resent and t >= 2.0 - 1e-9
    assert all(sim.apply(c) for c in resent)
    assert sim.bodies.robots["g2"].task == "c1"

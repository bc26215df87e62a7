"""The agent runtime over the in-memory bus: start-up order, held events, snapshots, body feed.

The wall clock is injected (each reading advances it a little), the world is played by a bare
bus that publishes each robot's `world/body/<id>` and answers `snapshot/world`, so these tests run in
milliseconds; tests/integration runs the same runtime as real processes over Zenoh.
"""

from __future__ import annotations

import itertools

import pytest

from agent.core import DecisionCore
from agent.events import Publish
from agent.runtime import AgentRuntime, NoWorld, RuntimeConfig
from missions.loader import load_mission
from protocol.memory_bus import MemoryNetwork
from protocol.messages import BodyState, Command, RobotState, Snapshot, Status, TaskBelief

MISSION = load_mission("missions/smoke.toml")


def ticking(step: float = 0.01):
    counter = itertools.count()
    return lambda: next(counter) * step


def publish_bodies(world, t: float, moved: float = 0.0) -> None:
    """What the world sends every robot's agent at sim time `t` (its own body)."""
    for r in MISSION.robots:
        world.publish(BodyState(time=t, speed=1.0, robot=RobotState(
            id=r.id, x=r.pose[0] + moved, y=r.pose[1], theta=0.0, battery=100.0)), sim_time=t)


@pytest.fixture
def net():
    return MemoryNetwork(seed=1)


def make_agents(net, wall):
    return {r.id: AgentRuntime(DecisionCore(MISSION, r.id), net.bus(r.id, MISSION.id),
                               RuntimeConfig(world_timeout=2.0), wall=wall)
            for r in MISSION.robots}


def test_the_runtime_waits_for_the_world_and_says_so(net) -> None:
    rt = make_agents(net, ticking())["r1"]
    rt.setup()
    with pytest.raises(NoWorld, match="no world/body .* mission 'smoke' within 2 s"):
        rt.wait_world()
    rt.stop()
    assert rt.wait_world() is False  # stopped: returns instead of waiting


def test_start_up_order_snapshots_and_the_first_turns(net) -> None:
    world = net.bus("world", MISSION.id)
    commands: list[Command] = []
    statuses: list[Status] = []
    world.subscribe(world.keys.family_all("cmd"), lambda k, e: commands.append(e.body))
    world.subscribe(world.keys.family_all("status"), lambda k, e: statuses.append(e.body))
    achieved = TaskBelief(task="carry-can", state="achieved", start=1.0, end=4.0)
    world.declare_queryable(world.keys.snapshot("world"), lambda k, p: [
        Snapshot(node="world", role="world", time=5.0, tasks=(achieved,))])
    world.declare_token()
    agents = make_agents(net, ticking())
    for rt in agents.values():
        rt.setup()
    # Tokens are up once subscribed; nobody answers snapshots before its core runs.
    assert {"r1", "r2", "r3"} <= world.alive_nodes()
    assert world.get(world.keys.snapshot("r1")) == []
    publish_bodies(world, 5.0)
    for rt in agents.values():
        assert rt.wait_world() is True
        assert rt.now() >= 5.0
    for rt in agents.values():
        rt.start()
    r1 = agents["r1"]
    # Peers' liveliness was held and fed before the start; the world's snapshot was merged.
    assert r1.core.b.alive == {"r1", "r2", "r3"}
    assert r1.core.b.tasks["carry-can"].achieved and r1.fed["Start"] == 1
    assert r1.fed["PeerJoined"] == 2
    replies = world.get(world.keys.snapshot("r1"))
    assert len(replies) == 1 and replies[0].body.role == "agent"
    assert {tb.task: tb.state for tb in replies[0].body.tasks}["carry-can"] == "achieved"
    # A few loop turns with the body moving: body updates, decisions, commands, heartbeats.
    for i in range(1, 30):
        publish_bodies(world, 5.0 + 0.1 * i, moved=0.05 * i)
        for rt in agents.values():
            rt.step()
        world.poll()
    assert r1.fed["BodyUpdate"] >= 2
    assert commands and {c.robot for c in commands} <= {"r1", "r2", "r3"}
    assert all(c.task != "carry-can" for c in commands)  # achieved per the snapshot
    assert {s.robot for s in statuses} == {"r1", "r2", "r3"}
    for rt in agents.values():
        rt.stop()
        rt.run()  # returns at once
        rt.bus.close()
    assert not ({"r1", "r2", "r3"} & world.alive_nodes())


def started_agents(net):
    world = net.bus("world", MISSION.id)
    world.declare_queryable(world.keys.snapshot("world"), lambda k, p: [
        Snapshot(node="world", role="world", time=5.0, tasks=())])
    world.declare_token()
    agents = make_agents(net, ticking())
    for rt in agents.values():
        rt.setup()
    publish_bodies(world, 5.0)
    for rt in agents.values():
        rt.wait_world()
        rt.start()
    return world, agents


def test_a_snapshot_is_built_when_asked_never_at_a_belief_change(net) -> None:
    """Rebuilt at every belief change in case someone asked, snapshots took 10 % of an agent's
    CPU at 30 robots; now each `get snapshot/<id>` builds one from the core as it is then."""
    world, agents = started_agents(net)
    r1 = agents["r1"]
    built: list[int] = []
    real = r1.core.snapshot
    r1.core.snapshot = lambda: (built.append(1), real())[1]
    version, answered = r1.core.b.version, r1.snapshots_built
    for i in range(1, 30):  # bodies move, robots decide, coalitions form: beliefs change
        publish_bodies(world, 5.0 + 0.1 * i, moved=0.05 * i)
        for rt in agents.values():
            rt.step()
        world.poll()
    assert r1.core.b.version > version and built == []
    replies = world.get(world.keys.snapshot("r1"))
    assert [env.body for env in replies] == [real()]  # exact: the beliefs of that moment
    assert len(built) == 1 and r1.snapshots_built == answered + 1


def test_a_cut_of_our_own_link_frees_nobody(net) -> None:
    # Our link to the router breaks: every token vanishes for us at once, the world's too.
    # (The liveliness callback is driven directly: the memory bus has no partitions.)
    _, agents = started_agents(net)
    r1 = agents["r1"]
    for node in ("world", "r2", "r3"):
        r1._on_liveliness(node, False)
    for _ in range(20):
        r1.step()
    assert r1.core.b.alive == {"r1", "r2", "r3"} and r1.fed["PeerLost"] == 0
    for node in ("world", "r2", "r3"):  # the link is back: everybody reappears
        r1._on_liveliness(node, True)
    r1.step()
    assert r1.fed["PeerLost"] == 0 and r1.fed["PeerJoined"] == 2  # (only the start's two)
    assert r1.fed["Resync"] == 1  # and the snapshots were read again


def test_a_cut_however_long_frees_nobody(net) -> None:
    # Counting the held losses after 10 s without the world freed the tasks of a team that
    # was still working them (a 12 s cut at 50 robots, and two coalitions on one task).
    _, agents = started_agents(net)
    r1 = agents["r1"]
    for node in ("world", "r2", "r3"):
        r1._on_liveliness(node, False)
    start = r1.wall()
    while r1.wall() - start < 60.0:
        r1.step()
    assert r1.core.b.alive == {"r1", "r2", "r3"} and r1.fed["PeerLost"] == 0


def test_a_robot_counted_lost_that_comes_back_is_asked_for_its_snapshot(net) -> None:
    # It may still work the task we freed when its token vanished (its link was cut): its
    # own snapshot tells the core, which settles the two coalitions (tests/agent).
    _, agents = started_agents(net)
    r1 = agents["r1"]
    r1._on_liveliness("r2", False)
    r1.step()
    assert "r2" not in r1.core.b.alive and r1.fed["Resync"] == 0
    r1._on_liveliness("r2", True)
    r1.step()
    assert "r2" in r1.core.b.alive and r1.fed["Resync"] == 1
    r1._on_liveliness("r3", True)  # one it never lost: nothing to read
    r1.step()
    assert r1.fed["Resync"] == 1


def test_a_peer_that_answers_after_a_cut_gets_longer_for_its_token(net) -> None:
    # At 50 robots tokens took seconds to follow the world's back: r2's is not back within the
    # settle, but r2 answered our snapshot query, so it is alive; r3 answered nothing.
    _, agents = started_agents(net)
    r1 = agents["r1"]
    for node in ("world", "r2", "r3"):
        r1._on_liveliness(node, False)
    agents["r3"].bus.close()
    r1.step()
    r1._on_liveliness("world", True)
    back = r1.wall()
    while r1.wall() - back < r1.cfg.rejoin_settle + 0.5:
        r1.step()
    assert "r3" not in r1.core.b.alive and "r2" in r1.core.b.alive
    while r1.wall() - back < r1.cfg.answered_settle + 0.5:
        r1.step()
    assert "r2" not in r1.core.b.alive  # its token never came back after all


def test_a_real_death_is_heard_at_once_and_one_during_a_cut_when_the_link_is_back(net) -> None:
    _, agents = started_agents(net)
    r1 = agents["r1"]
    r1._on_liveliness("r2", False)  # a real death: the world is still there
    r1.step()  # heard at once, in arrival order
    assert "r2" not in r1.core.b.alive and r1.fed["PeerLost"] == 1
    # A cut during which r3 dies: when the link returns, r3 does not, and is reported lost.
    r1._on_liveliness("world", False)
    r1._on_liveliness("r3", False)
    agents["r3"].bus.close()  # (it answers no snapshot query any more)
    r1.step()
    assert "r3" in r1.core.b.alive
    r1._on_liveliness("world", True)
    r1.step()
    assert "r3" in r1.core.b.alive  # the others' tokens may still be on their way back
    for _ in range(700):  # (each wall reading advances 0.01 s: past the 5 s settle)
        r1.step()
    assert "r3" not in r1.core.b.alive and r1.fed["PeerLost"] == 2


def test_losses_that_come_just_before_the_worlds_in_one_turn_are_held_too(net) -> None:
    _, agents = started_agents(net)
    r1 = agents["r1"]
    for node in ("r2", "r3", "world"):  # the burst of one cut, in another order
        r1._on_liveliness(node, False)
    r1.step()
    assert r1.core.b.alive == {"r1", "r2", "r3"} and r1.fed["PeerLost"] == 0
    for node in ("world", "r2", "r3"):
        r1._on_liveliness(node, True)
    for _ in range(150):
        r1.step()
    assert r1.core.b.alive == {"r1", "r2", "r3"} and r1.fed["PeerLost"] == 0


def test_a_journal_replays_to_the_same_core_across_a_revival(net, tmp_path) -> None:
    from agent.journal import JournalWriter, read_journal, replay

    world = net.bus("world", MISSION.id)
    world.declare_queryable(world.keys.snapshot("world"), lambda k, p: [
        Snapshot(node="world", role="world", time=5.0, tasks=())])
    world.declare_token()
    path = tmp_path / "r1.journal"
    wall = ticking()

    def life(t0: float, turns: int) -> AgentRuntime:
        rt = AgentRuntime(DecisionCore(MISSION, "r1"), net.bus("r1", MISSION.id),
                          RuntimeConfig(world_timeout=2.0), wall=wall, journal=JournalWriter(path))
        rt.setup()
        publish_bodies(world, t0)
        rt.wait_world()
        rt.start()
        for i in range(1, turns):
            publish_bodies(world, t0 + 0.1 * i, moved=0.05 * i)
            rt.step()
        rt.journal.close()
        rt.bus.close()
        return rt

    first, second = life(5.0, 20), life(9.0, 10)
    lives = []
    for _wall, _batch, actions, core in replay(MISSION, "r1", "dptss", read_journal(path)):
        if not lives or lives[-1] is not core:
            lives.append(core)
    assert len(lives) == 2  # the revival's Start began a fresh core
    for live, replayed in zip((first.core, second.core), lives):
        assert replayed.snapshot() == live.snapshot()
        assert replayed.b.version == live.b.version and replayed.now == live.now
    # A record cut short (the process killed mid-write) ends the stream, it is not an error.
    records = len(list(read_journal(path)))
    path.write_bytes(path.read_bytes()[:-3])
    assert len(list(read_journal(path))) == records - 1 > 0


def first_decisions(net, order: list[str], fresh: float, tasks: tuple = (),
                    agents: dict | None = None, mission=MISSION) -> dict[str, list]:
    """Start a mission's agents one after another (each after the earlier ones have decided
    and published) with the world's clock at `fresh`; what each core did first."""
    world = net.bus("world", mission.id)
    world.declare_queryable(world.keys.snapshot("world"), lambda k, p: [
        Snapshot(node="world", role="world", time=fresh, tasks=tasks)])
    world.declare_token()
    if agents is None:
        wall = ticking()
        agents = {r.id: AgentRuntime(DecisionCore(mission, r.id), net.bus(r.id, mission.id),
                                     RuntimeConfig(world_timeout=2.0), wall=wall)
                  for r in mission.robots}
    for rt in agents.values():
        rt.setup()
    def bodies(t: float) -> None:
        for r in mission.robots:
            world.publish(BodyState(time=t, speed=1.0, robot=RobotState(
                id=r.id, x=r.pose[0], y=r.pose[1], theta=0.0, battery=100.0)), sim_time=t)

    bodies(fresh)
    for rt in agents.values():
        assert rt.wait_world()
    firsts: dict[str, list] = {}
    for rid in order:
        bodies(max(fresh, RuntimeConfig().fresh_start))  # (the world's clock goes on)
        rt = agents[rid]
        handle = rt.core.handle_many
        rt.core.handle_many = lambda batch, rid=rid, handle=handle: firsts.setdefault(
            rid, handle(batch))
        rt.start()
        rt.core.handle_many = handle
        for other in agents.values():  # what it said reaches everybody (held by the others)
            other.bus.poll()
    return firsts


def test_at_a_mission_s_start_every_agent_makes_the_plan_its_peers_made_whoever_went_first():
    """Deciding at its own start time on what it had heard, each of 30 agents made another
    first plan (two leaders for one task, 51 of 80 auctions without an award)."""
    def said(firsts: dict[str, list]) -> dict[str, list]:  # (their times differ a little)
        return {rid: [(type(a.body).__name__, getattr(a.body, "task", ""),
                       getattr(a.body, "auction_id", ""), getattr(a.body, "members", ()))
                      for a in acts if isinstance(a, Publish)] for rid, acts in firsts.items()}

    from missions.generate import random_mission

    m = random_mission(12, 6, seed=1)  # (4 of its 6 agents decided otherwise, started last)
    ids = [r.id for r in m.robots]
    forward = said(first_decisions(MemoryNetwork(seed=1), ids, fresh=0.3, mission=m))
    backward = said(first_decisions(MemoryNetwork(seed=1), ids[::-1], fresh=0.3, mission=m))
    assert forward == backward  # the same first actions, whoever started first
    assert sum(1 for acts in forward.values()
               if any(k in ("Award", "Auction", "Intent") for k, *_ in acts)) >= 2


def test_a_robot_that_joins_a_mission_under_way_starts_from_the_snapshots():
    achieved = (TaskBelief(task="carry-can", state="achieved", start=1.0, end=4.0),)
    for fresh, knows in ((RuntimeConfig().fresh_start + 1.0, True), (0.3, False)):
        net = MemoryNetwork(seed=1)
        agents = make_agents(net, ticking())
        first_decisions(net, ["r1"], fresh=fresh, tasks=achieved, agents=agents)
        core = agents["r1"].core
        # (a fresh start asks nobody: all that happened since is in what it held)
        assert core.b.tasks["carry-can"].achieved is knows


def test_moved_objects_wait_for_the_next_batch_and_come_first_in_it(net) -> None:
    """Objects only matter where a controller chooses its drop point, in a decision another
    event brings: fed alone they cost every agent a decision per world second."""
    from protocol.messages import ObjectState, ObjectsMoved

    world, agents = started_agents(net)
    r1 = agents["r1"]
    for _ in range(5):  # what the start brought
        r1.step()
    box = MISSION.boxes[0]
    fed: list[list] = []
    real = r1.core.handle_many
    r1.core.handle_many = lambda batch: fed.append(list(batch)) or real(batch)
    for k in range(3):
        world.publish(ObjectsMoved(time=5.0, objects=(
            ObjectState(id=box.id, x=box.pos[0] + 0.5 * (k + 1), y=box.pos[1]),)), sim_time=5.0)
        r1.step()
    kinds = [[type(e).__name__ for e in batch] for batch in fed]
    assert ["WorldObjects"] not in kinds
    agents["r2"].bus.publish(Status(robot="r2", x=1.0, y=1.0, theta=0.0, battery=50.0,
                                    state="idle"),
                             sim_time=5.1)
    r1.step()
    kinds = [[type(e).__name__ for e in batch] for batch in fed]
    with_objects = [k for k in kinds if "WorldObjects" in k]
    assert with_objects == [with_objects[0]] and with_objects[0][0] == "WorldObjects"
    assert len(with_objects[0]) > 1 and r1.core.b.objects[box.id] == (box.pos[0] + 1.5,
                                                                        box.pos[1])


def test_a_strategy_with_messages_of_its_own_hears_them_and_others_do_not_listen(net) -> None:
    """The runtime subscribes to ext/<strategy>/* only for a strategy that has messages:
    robots running it hear each other's; a robot running another strategy is not sent them."""
    from protocol.extension import pack
    from protocol.messages import Extension
    from tests.agent import polite_strategy  # noqa: F401 (registers "polite")

    world = net.bus("world", MISSION.id)
    world.declare_queryable(world.keys.snapshot("world"), lambda k, p: [
        Snapshot(node="world", role="world", time=5.0, tasks=())])
    world.declare_token()
    agents = {r.id: AgentRuntime(DecisionCore(MISSION, r.id, "polite" if r.id != "r3"
                                              else "greedy"),
                                 net.bus(r.id, MISSION.id), RuntimeConfig(world_timeout=2.0),
                                 wall=ticking())
              for r in MISSION.robots}
    for rt in agents.values():
        rt.setup()
    publish_bodies(world, 5.0)
    for rt in agents.values():
        rt.wait_world()
        rt.start()
    agents["r2"].bus.publish(Extension(strategy="polite", kind="hello", task="carry-can",
                                       body=pack({"n": 1})), sim_time=5.0)
    for _ in range(5):
        for rt in agents.values():
            rt.step()
    assert agents["r1"].core.strategy.heard == [("r2", "hello", "carry-can", {"n": 1})]
    assert agents["r2"].core.strategy.heard == []  # (its own is not fed back)
    assert agents["r3"].bus.stats.received["ext"] == 0
    assert agents["r1"].bus.stats.received["ext"] == 1

"""`muster agent` as a process over Zenoh: start-up order, snapshots, heartbeat, clean exits."""

from __future__ import annotations

import os
import signal

import pytest

from protocol.messages import Snapshot, Status
from tests.integration.uprun import Observer

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(120)]


def agent_cmd(robot: str, router: str, log, verbose: bool = True) -> list[str]:
    return ["-m", "muster", "agent", "--id", robot, "--mission", "missions/smoke.toml",
            "--connect", router, "--log", str(log)] + (["-v"] if verbose else [])


def niceness(pid: int) -> int:
    with open(f"/proc/{pid}/stat") as f:
        return int(f.read().rsplit(")", 1)[1].split()[16])  # field 19 of proc(5)


def test_agent_waits_for_the_world_then_runs_and_exits_cleanly(procs, router, tmp_path):
    obs = Observer(router, "smoke")
    statuses: list[Status] = []
    obs.bus.subscribe(obs.bus.keys.family_all("status"), lambda k, e: statuses.append(e.body))
    try:
        a1 = procs.python(*agent_cmd("r1", router, tmp_path / "r1.log"),
                          ready=r"^AGENT_LISTENING r1", timeout=30, name="r1")
        a2 = procs.python(*agent_cmd("r2", router, tmp_path / "r2.log"), "--nice", "4",
                          ready=r"^AGENT_LISTENING r2", timeout=30, name="r2")
        assert niceness(a2.pid) - niceness(a1.pid) == 4  # --nice lowers its priority
        # Subscribed and visible, but no core runs (and no snapshot is served) before a world.
        obs.wait(lambda: {"r1", "r2"} <= obs.alive, 10, "the agents' tokens")
        assert obs.bus.get(obs.bus.keys.snapshot("r1"), timeout=0.5) == [] and not statuses
        procs.python("-m", "muster", "world", "missions/smoke.toml", "--connect", router,
                     "--speed", "10", ready=r"^WORLD_READY", timeout=30, name="world")
        a1.wait_for(r"^AGENT_READY r1", 20)
        a2.wait_for(r"^AGENT_READY r2", 20)
        obs.wait(lambda: obs.time > 3.0 and {s.robot for s in statuses} == {"r1", "r2"}, 30,
                 "both heartbeats")
        (snap,) = [e.body for e in obs.bus.get(obs.bus.keys.snapshot("r1"), timeout=2.0)]
        assert isinstance(snap, Snapshot) and snap.role == "agent" and snap.time > 0
        assert set(snap.alive) == {"r1", "r2"}  # r3 never came
        a1.signal(signal.SIGTERM)
        a2.signal(signal.SIGINT)
        assert a1.wait(15) == 0 and a2.wait(15) == 0
        assert "AGENT_DONE r1" in a1.output() and "AGENT_DONE r2" in a2.output()
        obs.wait(lambda: not ({"r1", "r2"} & obs.alive), 10, "the tokens gone")
    finally:
        obs.close()
    log = (tmp_path / "r1.log").read_text()
    # (the world came up after the agents: they decide on the mission's start, no snapshots)
    assert "decides at the mission's start" in log and "robot r2 joined" in log


def zenoh_pools(pid: int) -> set[str]:
    """The zenoh runtime pools with threads in process `pid` (threads are named <pool>-<n>)."""
    names = set()
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/comm") as f:
            names.add(f.read().strip())
    pools = {"app", "acc", "tx", "rx", "net"}
    return {n.rsplit("-", 1)[0] for n in names if n.rsplit("-", 1)[0] in pools}


def test_an_agent_runs_zenoh_on_one_pool(procs, router, tmp_path):
    """Six zenoh worker threads (tx, rx x2, net, acc, app) per agent were a quarter of its CPU
    with 30 agents on 2 cores; one client link needs one."""
    agent = procs.python(*agent_cmd("r1", router, tmp_path / "r1.log"),
                         ready=r"^AGENT_LISTENING r1", timeout=30, name="r1")
    assert zenoh_pools(agent.pid) == {"app"}
    agent.signal(signal.SIGTERM)
    assert agent.wait(15) == 0


def test_agent_without_a_world_gives_up_with_a_sentence(procs, router, tmp_path):
    agent = procs.python(*agent_cmd("r1", router, tmp_path / "r1.log", verbose=False),
                         "--world-timeout", "1", name="r1")
    assert agent.wait(30) == 2
    out = agent.output()
    assert "no world/body from the world of mission 'smoke' within 1 s" in out
    assert "Traceback" not in out

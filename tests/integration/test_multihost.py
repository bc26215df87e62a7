"""muster across hosts (issue 16): three network namespaces as three hosts, a router in each.

Host a runs the world and the monitor; hosts b and c three robots each; every process is a
client of its host's router (`tcp/127.0.0.1:7447`, each namespace has its own loopback) and the
routers of b and c connect to a's over their veth link, with deploy/router.json5 as it ships
but for the connect line (as an operator edits it). Mid-mission c's link goes down: b's robots
must count c's lost (liveliness through the routers, after the routers' lease) and take over
their tasks; when the link is back c's robots rejoin, the mission is achieved, and the
monitor's event log passes the run invariants (no task achieved twice among them).

Root only (network namespaces); skipped with the reason elsewhere. The figures (detection of
the cut host, reassignment, makespan) are printed: run with -s to see them.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from missions.loader import load_mission
from monitor.invariants import check
from tests.helpers.eventlog import EventTail, kinds
from tests.helpers.netns import Hosts, NetnsUnavailable, why_unavailable
from tests.helpers.procs import REPO, Child, ProcessGroup

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(240),
              pytest.mark.skipif(why_unavailable() is not None,
                                 reason=why_unavailable() or "")]

PORT = 7447  # every namespace is a fresh network stack: the deploy port is free in each
LOCAL = f"tcp/127.0.0.1:{PORT}"
MISSION, ROBOTS, SPEED = "missions/warehouse.toml", 6, 4.0
ON_HOST = {"b": ["r1", "r2", "r3"], "c": ["r4", "r5", "r6"]}


@pytest.fixture
def hosts(procs: ProcessGroup) -> Iterator[Hosts]:
    try:
        made = Hosts.star(f"mh{os.getpid() % 10000}", ["a", "b", "c"])
    except NetnsUnavailable as exc:
        pytest.skip(str(exc))
    try:
        yield made
    finally:
        procs.stop_all()  # a namespace lives on while a process is inside it
        made.close()


def router_config(tmp: Path, host: str, connect: list[str]) -> Path:
    """deploy/router.json5 with this host's connect endpoints, as its operator would edit it."""
    cfg = zenoh.Config.from_file(str(REPO / "deploy" / "router.json5"))
    cfg.insert_json5("connect/endpoints", json.dumps(connect))
    path = tmp / f"router-{host}.json5"
    path.write_text(str(cfg))  # str() is the whole config as JSON, which JSON5 reads
    return path


def held_by(events: list[dict], robots: list[str]) -> dict[str, float]:
    """Unachieved tasks awarded to a coalition with one of `robots` that it has not left nor
    been stopped on, with the sim time of their award (as monitor.metrics counts what a dead
    robot held)."""
    held: dict[str, tuple[str, float]] = {}  # auction id -> (task, t)
    for e in events:
        k = e["kind"]
        if k == "award" and set(e["members"]) & set(robots):
            held[e["auction_id"]] = (e["task"], e["t"])
        elif k == "leave" and e["robot"] in robots or k == "task_interrupted":
            held.pop(e["auction_id"], None)
        elif k == "task_achieved":
            held = {a: v for a, v in held.items() if v[0] != e["task"]}
    return dict(held.values())


def muster(hosts: Hosts, host: str, *args: str) -> list[str]:
    return hosts.exec_cmd(host, [sys.executable, "-m", "muster", *args])


def test_a_host_cut_off_mid_mission_is_taken_over_and_rejoins(procs, hosts, tmp_path) -> None:
    run_dir = tmp_path / "run"
    watch: list[Child] = []

    def start(host: str, name: str, *args: str) -> Child:
        child = procs.spawn(muster(hosts, host, *args), name=name)
        watch.append(child)
        return child

    def ready(*pairs: tuple[Child, str]) -> None:
        # Started together, waited for together: a loaded machine takes seconds per process.
        for child, pattern in pairs:
            child.wait_for(pattern, 60)

    ready((start("a", "router-a", "router", "--config", str(router_config(tmp_path, "a", []))),
           r"^ROUTER_READY"))
    ready(*((start(h, f"router-{h}", "router", "--config", str(router_config(
        tmp_path, h, [f"tcp/{hosts.hub_addr(h)}:{PORT}"]))), r"^ROUTER_READY")
        for h in ("b", "c")))
    ready((start("a", "monitor", "monitor", "--mission", MISSION, "--robots", str(ROBOTS),
                 "--connect", LOCAL, "--run-dir", str(run_dir)), r"^MONITOR_READY"),
          *((start(h, r, "agent", "--id", r, "--mission", MISSION, "--robots", str(ROBOTS),
                   "--connect", LOCAL, "--log", str(run_dir / "logs" / f"{r}.log")),
             rf"^AGENT_LISTENING {r}") for h, robots in ON_HOST.items() for r in robots))
    log = EventTail(run_dir / "events.jsonl")
    everyone = {r for rs in ON_HOST.values() for r in rs}
    # The monitor on a sees every robot's token: the router mesh routes liveliness.
    log.wait(lambda ev: everyone <= {e["robot"] for e in kinds(ev, "robot_alive")}, 30,
             "token of every robot at the monitor", watch)
    ready((start("a", "world", "world", MISSION, "--robots", str(ROBOTS), "--speed",
                 f"{SPEED:g}", "--connect", LOCAL), r"^WORLD_READY"))

    # Cut c once the mission is under way and a robot of c is working on a task.
    def c_busy(ev: list[dict]) -> bool:
        return len(kinds(ev, "task_achieved")) >= 2 and bool(held_by(ev, ON_HOST["c"]))

    log.wait(c_busy, 60, "a task started by a robot of host c", watch)
    cut_at = time.time()
    hosts.cut("c")

    def lost(ev: list[dict]) -> dict[str, dict] | None:
        dead = {e["robot"]: e for e in kinds(ev, "robot_dead") if e["wall"] >= cut_at}
        return dead if set(ON_HOST["c"]) <= set(dead) else None

    dead = log.wait(lost, 30, "loss of host c's robots at the monitor", watch)
    assert set(dead) == set(ON_HOST["c"]), f"robots of b lost too: {sorted(dead)}"

    # What c's robots held when the monitor counted them lost (the log before their deaths).
    held = held_by(log.events[:min(log.events.index(d) for d in dead.values())], ON_HOST["c"])
    assert held, "c's robots held no task at the cut"

    def taken_over(ev: list[dict]) -> list[dict] | None:
        # (A carry whose item the world let go of inside the drop-off zone, as it does when
        # its carrier is lost, is achieved then without anyone: nothing left to reassign.)
        done = {e["task"] for e in kinds(ev, "task_achieved") if not e.get("robots")}
        again = [e for e in kinds(ev, "reassigned") if e["wall"] >= cut_at]
        return again if set(held) <= {e["task"] for e in again} | done else None

    reassigned = log.wait(taken_over, 60, f"c's tasks {sorted(held)} reassigned", watch)
    assert all(set(e["robots"]) <= set(ON_HOST["b"]) for e in reassigned), reassigned
    back_at = time.time()
    hosts.restore("c")

    def rejoined(ev: list[dict]) -> list[dict] | None:
        back = [e for e in kinds(ev, "robot_alive") if e["wall"] >= back_at]
        return back if set(ON_HOST["c"]) <= {e["robot"] for e in back} else None

    back = log.wait(rejoined, 30, "host c's robots back at the monitor", watch)
    end = log.wait(lambda ev: kinds(ev, "run_end"), 90, "the mission's end", watch)[0]
    assert end["achieved"] is True, end

    events = log.read()
    mission = load_mission(run_dir / "mission.toml")
    assert check(events, mission) == []
    achieved = [e["task"] for e in kinds(events, "task_achieved")]
    assert sorted(achieved) == sorted(t.id for t in mission.tasks)  # each once
    detection = sorted(d["wall"] - cut_at for d in dead.values())
    print(f"\nmultihost: achieved={end['achieved']} makespan={end['makespan']:.2f} sim s; "
          f"cut host c detected lost after {detection[0]:.2f}-{detection[-1]:.2f} s; "
          f"reassigned {len(reassigned)} task(s) to "
          f"{sorted({r for e in reassigned for r in e['robots']})} "
          f"{reassigned[0]['wall'] - cut_at:.2f}-{reassigned[-1]['wall'] - cut_at:.2f} s after "
          f"the cut; rejoined {max(e['wall'] for e in back) - back_at:.2f} s after the link "
          "came back")

"""The operator's side of a secured run (`muster up --secure`, issue 16): the commands that
reach a running run connect as `operator` with the run's own password, the disruption tools
connect as somebody the ACL knows, and zenoh's log stays off a command's stdout.

Every process connects through the run's router, which admits only the run's users; the
test's own observer connects as the operator too (<run>/secure/operator.password)."""

from __future__ import annotations

import json
import re
from collections import Counter
from pathlib import Path

import pytest

from monitor.invariants import check
from muster.secure_run import operator_access
from muster.zenoh_access import base_config
from protocol.inbound import DECODE_REASONS, SENDER_MISMATCH
from tests.helpers.procs import Child, ProcessGroup
from tests.integration.uprun import (Observer, assert_all_gone, finish, mission_of, muster,
                                    start_up)

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(240)]

SMOKE = "missions/smoke.toml"


def secured_run(procs: ProcessGroup, run_dir: Path, *args: str) -> tuple[Child, str]:
    """`muster up --secure` of the smoke mission in the background, once every process is up;
    (the child, its router's endpoint). At 1.5x its 36 sim s last about 24 s: room for five
    commands to start one after the other on a loaded machine before r1 and r3 finish alone."""
    up = start_up(procs, run_dir, SMOKE, "--secure", "--speed", "1.5", *args)
    up.wait_for(r"robots up, world at", timeout=90)
    return up, json.loads((run_dir / "pids.json").read_text())["router"]


def robot_alive(status: dict, robot: str) -> bool:
    return next(r for r in status["robots"] if r["id"] == robot)["alive"]


def test_kill_status_watch_revive_reach_a_secured_run(procs, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up, router = secured_run(procs, run_dir)
    # Without the run's credentials its router lets nobody in: the commands below get in
    # because they present the operator's. Zenoh's own lines about the refused handshake go
    # to stderr; stdout stays the command's (empty here).
    refused = muster("status", "--json", "--connect", router, "--mission", "smoke")
    assert refused.returncode == 2 and "cannot connect" in refused.stderr, refused
    assert refused.stdout == "", refused.stdout
    obs = Observer(router, "smoke", base=base_config(operator_access(run_dir)))
    try:
        obs.wait(lambda: obs.time >= 1.0 and {"r1", "r2", "r3"} <= obs.alive, 60,
                 "the run under way", up)
        killed = muster("kill", "r2", "--run-dir", str(run_dir))
        assert killed.returncode == 0 and "killed r2" in killed.stdout, killed.stderr
        obs.wait(lambda: "r2" not in obs.alive, 10, "r2's death")
        status = muster("status", "--json", "--run-dir", str(run_dir))
        assert status.returncode == 0, status.stderr
        picture = json.loads(status.stdout)  # stdout holds the JSON and nothing else
        assert not robot_alive(picture, "r2") and robot_alive(picture, "r1"), picture["robots"]
        watched = muster("watch", "--duration", "1", "--run-dir", str(run_dir))
        assert watched.returncode == 0 and re.search(r"\[watch\] t=.* robots 2/3",
                                                    watched.stdout), watched
        ps = muster("ps", "--json", "--run-dir", str(run_dir))
        assert ps.returncode == 0, ps.stderr
        revived = muster("revive", "r2", "--run-dir", str(run_dir))
        assert revived.returncode == 0 and "revived r2" in revived.stdout, revived.stderr
        obs.wait(lambda: "r2" in obs.alive, 10, "r2 alive again")
    finally:
        obs.close()
    run = finish(up, run_dir)
    assert run.rc == 0 and run.summary["achieved"], run.output
    assert [e["robot"] for e in run.events if e["kind"] == "robot_killed"] == ["r2"]
    assert any(e["kind"] == "robot_dead" and e["robot"] == "r2" for e in run.events)
    assert next(p for p in run.summary["processes"] if p["name"] == "r2")["revived"] == 1
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_a_rogue_robot_in_a_secured_run_is_refused_on_the_others_keys(procs, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, SMOKE, "--secure", "--speed", "3", "--fault", "flood:r2@2+12")
    run = finish(up, run_dir)
    assert run.rc == 0 and run.summary["achieved"], run.output
    rogue = next(p for p in run.table["processes"] if p["role"] == "rogue")
    assert rogue["argv"][rogue["argv"].index("--user") + 1] == "r2"  # a robot turned rogue
    note = run.summary["faults"][0]["note"]
    sent = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", note)}
    assert note.startswith("ROGUE_DONE") and sent["foreign_key"] > 0 and sent["malformed"] > 0
    rejected = Counter()
    for e in run.events:
        if e["kind"] == "rejected":
            rejected[e["reason"]] += e["count"]
    # What it put on r2's own keys passed the router and the monitor dropped it; what it put
    # on other robots' keys (statuses signed r2) never reached the monitor: the ACL refused it.
    assert sum(rejected[r] for r in DECODE_REASONS) > 0, rejected
    assert rejected[SENDER_MISMATCH] == 0, rejected
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)

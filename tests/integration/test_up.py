"""`muster up` end to end: real router, world, monitor and agent processes on 127.0.0.1.

Each test runs a small mission at 3-10x real time (3 where a kill or a restart must land well
before the end: `muster kill` / `revive` take a second or two to start), bounded by --timeout, and checks the outcome
from what the run leaves behind (exit code, summary.json, pids.json, the monitor's event log)
plus, where a test must act at the right moment, from its own client of the run's router.

Every test runs the default strategy, dptss.
"""

from __future__ import annotations

import pytest

from agent.journal import read_journal, replay
from monitor.invariants import check

from tests.helpers.procs import start_router
from tests.integration.uprun import (MISSIONS, Observer, agents_views, assert_all_gone, finish,
                                    mission_of, muster, start_up)

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(180)]


def test_up_runs_a_mission_with_one_process_per_robot(procs, tmp_path) -> None:
    run_dir, out = tmp_path / "run", tmp_path / "summary.json"
    up = start_up(procs, run_dir, "missions/smoke.toml", "--robots", "4", "--speed", "10",
                  "--json", str(out))
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    s = run.summary
    assert s["achieved"] is True and s["mission"] == "smoke" and s["robots"] == 4
    assert s["strategy"] == "dptss" and s["reason"] == "achieved"
    assert out.read_text() == (run_dir / "summary.json").read_text()
    agents = [p for p in s["processes"] if p["role"] == "agent"]
    assert sorted(p["name"] for p in agents) == ["r1", "r2", "r3", "r4"]
    assert len({p["pid"] for p in agents}) == 4  # one OS process each
    assert {p["role"] for p in s["processes"]} == {"router", "world", "monitor", "agent"}
    assert [t["state"] for t in s["tasks"]] == ["achieved"] * 4
    meet = next(t for t in s["tasks"] if t["id"] == "meet")
    assert len(meet["coalition"]) == 2 and meet["start"] < meet["end"] <= s["makespan"]
    assert 0 < s["makespan"] < 120 and s["wall_seconds"] > 0
    assert s["messages_total"] == sum(s["messages"].values()) > 0
    for p in run.table["processes"]:  # one log per process, the mission as run
        assert (run_dir / "logs" / f"{p['name']}.log").stat().st_size > 0
    assert len(mission_of(run_dir).robots) == 4  # resized, as run
    assert "[up] t=" in run.output and "tasks  4/4" in run.output
    assert check(run.events, mission_of(run_dir)) == []
    # --journal: each agent's core can be rebuilt offline from what it was fed.
    replayed = list(replay(mission_of(run_dir), "r1", "dptss",
                           read_journal(run_dir / "logs" / "r1.journal")))
    assert replayed and any(ts.achieved for ts in replayed[-1][3].b.tasks.values())
    views = agents_views(run_dir)  # what a failing run's message ends with
    assert views.count(" batches, sim ") == 4 and "no agents' views" not in views, views
    assert_all_gone(run)


def test_two_agents_killed_mid_mission(procs, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "relay.toml"), "--speed", "10",
                  "--kill", "r3@3", "--kill", "r4@5")
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    s = run.summary
    assert s["achieved"] is True
    killed = {k["robot"]: k for k in s["killed"]}
    assert set(killed) == {"r3", "r4"}
    for k in killed.values():
        assert k["at"] >= k["requested_at"] and k["detection_ms"] is not None
        assert 0 <= k["detection_ms"] < 1000  # liveliness: milliseconds, not the lease
        if k["tasks"]:  # what it was on went to someone else
            assert k["reassign_ms"] is not None and k["reassign_ms"] > 0, k
    assert any(k["tasks"] for k in killed.values()), "no kill freed a task"
    freed = {t for k in killed.values() for t in k["tasks"]}
    reassigned = {e["task"] for e in run.events if e["kind"] == "reassigned"}
    assert freed <= reassigned
    assert s["reallocations"] >= len(freed)
    assert check(run.events, mission_of(run_dir)) == []
    dead = {p["pid"] for p in s["processes"] if p["name"] in killed}
    assert_all_gone(run, tuple(dead))


def test_coalition_member_killed_while_pushing_is_replaced(procs, router, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "duo.toml"), "--speed", "3",
                  "--router", router)
    obs = Observer(router, "duo")
    try:
        def pushing():
            return next((e for e in obs.events if e.task == "push-crate" and len(e.robots) == 2
                         and e.state == "progress" and e.progress >= 0.15), None)

        obs.wait(lambda: pushing() is not None, 60, "the coalition pushing", up)
        victim = sorted(pushing().robots)[0]
        done = muster("kill", victim, "--run-dir", str(run_dir))
        assert done.returncode == 0 and f"killed {victim}" in done.stdout, done.stderr
    finally:
        obs.close()
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    repaired = [e for e in run.events if e["kind"] == "reassigned" and e["task"] == "push-crate"]
    assert repaired and victim not in repaired[-1]["robots"], run.events
    achieved = [e for e in run.events if e["kind"] == "task_achieved"]
    assert [e["task"] for e in achieved] == ["push-crate"]
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_revived_agent_rejoins_without_undoing_achieved_tasks(procs, router, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "relay.toml"), "--speed", "3",
                  "--router", router)
    obs = Observer(router, "relay")
    try:
        obs.wait(lambda: obs.time >= 1.0, 60, "the run under way", up)
        killed = muster("kill", "r3", "--run-dir", str(run_dir))
        assert killed.returncode == 0, killed.stderr
        obs.wait(lambda: "r3" not in obs.alive, 10, "r3's death")
        # The first wave gets done without r3; r3 comes back for the second.
        obs.wait(lambda: len(obs.achieved()) >= 2, 60, "two achieved tasks", up)
        first = obs.achieved()
        revived = muster("revive", "r3", "--run-dir", str(run_dir))
        assert revived.returncode == 0 and "revived r3" in revived.stdout, revived.stderr
        obs.wait(lambda: "r3" in obs.alive, 10, "r3 alive again")
    finally:
        obs.close()
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    r3 = next(p for p in run.summary["processes"] if p["name"] == "r3")
    assert r3["revived"] == 1
    log = (run_dir / "logs" / "r3.log").read_text()
    assert log.count("AGENT_READY r3") == 2 and "--- revived" in log
    # Its second life started from its peers' and the world's beliefs: nothing redone.
    restart = log.split("--- revived")[1]
    assert "snapshot(s) from" in restart and "r1" in restart and "world" in restart
    alive_r3 = [e for e in run.events if e["kind"] == "robot_alive" and e["robot"] == "r3"]
    assert len(alive_r3) == 2
    started_after = [e for e in run.events if e["kind"] == "task_started"
                     and e["task"] in first and e["t"] > alive_r3[1]["t"]]
    assert not started_after
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_monitor_killed_and_restarted_mid_run(procs, router, tmp_path) -> None:
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "relay.toml"), "--speed", "3",
                  "--router", router)
    obs = Observer(router, "relay")
    try:
        obs.wait(lambda: len(obs.achieved()) >= 1, 60, "a first achieved task", up)
        killed = muster("kill", "monitor", "--run-dir", str(run_dir))
        assert killed.returncode == 0, killed.stderr
        obs.wait(lambda: "monitor" not in obs.alive, 10, "the monitor's death")
        # Tasks get done while no monitor listens; its successor recovers them.
        obs.wait(lambda: len(obs.achieved()) >= 2, 60, "more achieved tasks", up)
        revived = muster("revive", "monitor", "--run-dir", str(run_dir))
        assert revived.returncode == 0, revived.stderr
    finally:
        obs.close()
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    s = run.summary
    assert s["achieved"] is True
    for t in s["tasks"]:  # complete: every task with its times and coalition
        assert t["state"] == "achieved" and t["end"] is not None, t
        assert t["start"] is not None and t["coalition"], t
    assert any(e["kind"] == "monitor_restart" for e in run.events)
    assert next(p for p in s["processes"] if p["name"] == "monitor")["revived"] == 1
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_router_restarted_mid_run_loses_nobody(procs, router_proc, tmp_path) -> None:
    """docs/architecture.md §9: a router restarted. Every client loses every token at once and
    gets them back: the team carries on, and nobody is logged dead (the monitor's cut guard)."""
    run_dir = tmp_path / "run"
    endpoint = router_proc.endpoint
    up = start_up(procs, run_dir, str(MISSIONS / "relay.toml"), "--speed", "3",
                  "--router", endpoint)
    obs = Observer(endpoint, "relay")
    try:
        obs.wait(lambda: len(obs.achieved()) >= 1, 60, "a first achieved task", up)
        before = len(obs.achieved())
        router_proc.child.kill()
        router_proc.child.wait(5)
        start_router(procs, endpoint)
        obs.wait(lambda: len(obs.achieved()) > before, 60, "a task achieved after the restart",
                 up)
    finally:
        obs.close()
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    assert run.summary["achieved"] is True
    assert [e for e in run.events if e["kind"] == "robot_dead"] == []
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)


def test_a_launcher_killed_outright_leaves_no_orphans(procs, tmp_path) -> None:
    """Even SIGKILL, which no cleanup code survives: every child asked Linux for SIGTERM on
    its launcher's death (PR_SET_PDEATHSIG) and stops as on a normal shutdown."""
    import json
    import os
    import signal
    import time

    from muster.children import alive

    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, "missions/smoke.toml", "--speed", "1", timeout=120)
    up.wait_for(r"\[up\] t=", timeout=60)  # everyone is up and the mission runs
    pids = [p["pid"] for p in json.loads((run_dir / "pids.json").read_text())["processes"]]
    assert pids and all(alive(p) for p in pids)
    os.kill(up.popen.pid, signal.SIGKILL)
    deadline = time.monotonic() + 20
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        up.popen.poll()
        time.sleep(0.1)  # polling process state: there is no event to wait on
    assert [p for p in pids if alive(p)] == []


def test_a_run_that_cannot_progress_ends_as_stalled_saying_what_is_stuck(procs, tmp_path):
    """The crate is walled in: its pushers make no progress, give it up (saying so), the
    other takes it over and gives up too; with nothing started, advanced or achieved for the
    stall bound, the launcher ends the run as stalled, exit 1, naming the task."""
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "boxed.toml"), "--speed", "10",
                  # Room for both give-ups: each member's stall bound is 20 s + twice the
                  # push's nominal 18 s + its drive allowance (missions.timing.stall_bound).
                  "--stall-timeout", "200")
    run = finish(up, run_dir)
    assert run.rc == 1, run.output
    s = run.summary
    assert s["achieved"] is False and s["makespan"] is None
    assert s["stall_bound"] == 200  # (the report shades the stalls by it)
    assert s["reason"].startswith("stalled: no task started, advanced or achieved for ")
    assert "free-crate" in s["reason"] and "gave it up" in s["reason"], s["reason"]
    stalls = [e for e in run.events if e["kind"] == "task_stalled"]
    assert stalls and all(e["task"] == "free-crate" for e in stalls)
    assert all(e["reason"].startswith("no progress for ") for e in stalls)
    assert {e["robot"] for e in stalls} == {"r1", "r2"}  # each tried, the other after it
    # The checker's feasibility is logical (capabilities, counts), not physical: walls around
    # the crate are beyond it, so only that invariant may fail here, and nothing was unsafe.
    assert {v.invariant for v in check(run.events, mission_of(run_dir))} <= {"feasible-achieved"}
    assert_all_gone(run)


def test_an_outside_client_attaches_at_the_listen_endpoint(procs, tmp_path) -> None:
    """`muster up --listen`: the run's router also listens where the user said, so a client
    that was told nothing else (no run directory) sees the team there."""
    import time

    from protocol.zenoh_bus import ZenohBus
    from tests.helpers.procs import free_endpoint

    endpoint, run_dir = free_endpoint(), tmp_path / "run"
    up = start_up(procs, run_dir, "missions/smoke.toml", "--speed", "5", "--listen", endpoint)
    seen: set[str] = set()
    deadline = time.monotonic() + 60
    bus = None
    try:
        while not {"world", "monitor", "r1"} <= seen and time.monotonic() < deadline:
            if bus is None:
                try:  # the router comes up with the run: retry until it listens
                    bus = ZenohBus("outsider", "smoke", endpoint, connect_timeout_ms=1000)
                except Exception:
                    continue
            seen |= bus.alive_nodes(timeout=1.0)
    finally:
        if bus is not None:
            bus.close()
    assert {"world", "monitor", "r1"} <= seen
    run = finish(up, run_dir)
    assert run.rc == 0, run.output


def test_optional_tasks_and_windows_end_a_run_when_nothing_more_can_happen(procs,
                                                                          tmp_path) -> None:
    """An optional task whose window passed is skipped for good: the run ends achieved (not at
    the stall bound or the timeout), and a task with a window starts at its earliest start."""
    run_dir = tmp_path / "run"
    up = start_up(procs, run_dir, str(MISSIONS / "windows.toml"), "--speed", "10")
    run = finish(up, run_dir)
    assert run.rc == 0, run.output
    s = run.summary
    assert s["achieved"] is True and s["reason"] == "achieved"
    state = {t["id"]: t for t in s["tasks"]}
    assert state["must"]["state"] == "achieved" and state["early"]["state"] != "achieved"
    assert state["call"]["start"] >= 15.0 - 1e-6
    assert s["makespan"] == max(state["must"]["end"], state["call"]["end"])
    ends = [e for e in run.events if e["kind"] == "run_end"]
    assert ends and ends[-1]["achieved"] is True and ends[-1]["reason"] == "achieved"
    assert check(run.events, mission_of(run_dir)) == []
    assert_all_gone(run)

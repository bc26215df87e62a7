"""The secured key space on 127.0.0.1 (issue 16): routers configured from deploy/ and from
`muster deploy acl`, attacks that each must be refused by the router, legitimate traffic that
must pass. Defence in depth without any ACL (an envelope sender that disagrees with the key's
robot id is rejected and counted by every receiver) is tests/protocol/test_bus_contract.py's
test_sender_and_key_mismatch_are_rejected_and_counted, on both buses; the monitor logs those
counts (monitor/runtime.py, "rejected" events)."""

from __future__ import annotations

import stat
import time
from pathlib import Path

import pytest

from missions.loader import load_mission
from muster.zenoh_access import ZenohAccess, base_config
from protocol import messages as m
from protocol.bus import BusError
from protocol.inbound import SENDER_MISMATCH
from protocol.keys import KeySpace
from protocol.zenoh_bus import ZenohBus
from tests.helpers.certs import make_ca, make_cert
from tests.helpers.procs import REPO, ProcessGroup, free_port
from tests.integration.uprun import finish, start_up

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(240)]

DEPLOY = REPO / "deploy"
SMOKE = "missions/smoke.toml"
NODES = ("r1", "r2", "r3", "world", "monitor", "operator", "router")
KEYS = KeySpace("smoke")
TASKS = [t.id for t in load_mission(REPO / SMOKE).tasks]
FORGED = "forged"  # marks every forged message, so the sink can tell them from real ones


def deploy_config(name: str, tmp_path: Path, replace: dict[str, str]) -> Path:
    """deploy/<name> with its host paths and ports replaced by the test's own."""
    text = (DEPLOY / name).read_text()
    for old, new in replace.items():
        assert old in text, f"{name} no longer mentions {old}"
        text = text.replace(old, new)
    out = tmp_path / name
    out.write_text(text)
    return out


def start_router(procs: ProcessGroup, *args: str) -> str:
    child = procs.python("-m", "muster", "router", *args, ready=r"^ROUTER_READY (\S+)",
                         timeout=20, name="router")
    return child.match.group(1)


def passwords(tmp_path: Path) -> tuple[Path, dict[str, ZenohAccess]]:
    """A users file for every node of the smoke mission, and each node's credentials."""
    users, access = tmp_path / "users.txt", {}
    lines = []
    for node in NODES:
        pw = tmp_path / f"{node}.password"
        pw.write_text(f"pw-{node}-secret\n")
        lines.append(f"{node}:pw-{node}-secret\n")
        access[node] = ZenohAccess(user=node, password_file=pw)
    users.write_text("".join(lines))
    return users, access


def bus(node: str, endpoint: str, acc: ZenohAccess) -> ZenohBus:
    return ZenohBus(node, "smoke", endpoint, base=base_config(acc), connect_timeout_ms=2000)


class Sink:
    """A subscriber on the whole mission: every message it accepted, and what it rejected."""

    def __init__(self, b: ZenohBus) -> None:
        self.bus, self.got = b, []
        b.subscribe(KEYS.all(), lambda key, env: self.got.append((key, env.body)))

    def until(self, predicate, what: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < deadline, f"no {what} within {timeout} s"
            self.bus.poll(timeout=0.05)

    def rejected(self) -> int:
        return self.bus.stats.rejected.get(SENDER_MISMATCH, 0)

    def forged(self) -> list[tuple[str, m.Body]]:
        return [(k, b) for k, b in self.got if FORGED in (getattr(b, "auction_id", ""),
                                                          getattr(b, "detail", ""),
                                                          getattr(b, "target", ""))]

    def achieved(self) -> set[str]:
        return {b.task for _, b in self.got if isinstance(b, m.TaskEvent)
                and b.state == "achieved"}


def impersonate(sink: Sink, endpoint: str, creds: ZenohAccess, owner: str, as_node: str,
                forged: list[m.Body]) -> None:
    """Publish `forged` as `as_node` with `owner`'s credentials `creds`, then a barrier on the credentials' own
    key signed `as_node`: the router lets the barrier through (its key is theirs) and the sink
    rejects it (sender mismatch). Messages of one session reach a subscriber in order, so once
    the barrier is counted every forged message that passed the router has arrived too."""
    before = sink.rejected()
    with bus(as_node, endpoint, creds) as b:
        barrier_key = KEYS.bid("t_probe", owner)
        assert b.wait_subscribers(barrier_key, "bid", timeout=5.0)
        for body in forged:
            b.wait_subscribers(b.keys.for_body(as_node, body), body.TYPE, timeout=1.0)
            b.publish(body)
        b.publish(m.Bid(task="t_probe", auction_id="probe", role=0, cost=1.0), key=barrier_key)
        sink.until(lambda: sink.rejected() > before, f"the barrier of {as_node}")


def test_usrpwd_router_from_deploy_admits_only_known_users(procs, tmp_path) -> None:
    users, access = passwords(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    cfg = deploy_config("router-usrpwd.json5", tmp_path, {
        "/etc/muster/users.txt": str(users), "tcp/127.0.0.1:7447": endpoint})
    start_router(procs, "--config", str(cfg))
    wrong = tmp_path / "wrong.password"
    wrong.write_text("guess\n")
    with pytest.raises(BusError, match="cannot connect"):
        ZenohBus("r1", "smoke", endpoint, connect_timeout_ms=2000)  # no credentials
    with pytest.raises(BusError, match="cannot connect"):
        bus("r1", endpoint, ZenohAccess(user="r1", password_file=wrong))
    with pytest.raises(BusError, match="cannot connect"):
        bus("r1", endpoint, ZenohAccess(user="r1", password_file=tmp_path / "r2.password"))
    with bus("r1", endpoint, access["r1"]) as ok:
        assert ok.router_connected()
    # The command says it in one line on stderr, exit 2; zenoh's own log lines of the refused
    # handshake go to stderr too, never to stdout (docs/zenoh.md §9).
    child = procs.python("-m", "muster", "monitor", "--mission", SMOKE, "--connect", endpoint,
                         "--run-dir", str(tmp_path / "run"), "--user", "monitor",
                         "--password-file", str(wrong), name="monitor")
    assert child.wait(30) == 2
    errors = [line for line in child.stderr_lines if line.startswith("muster:")]
    assert len(errors) == 1 and errors[0].startswith("muster: error: node 'monitor': cannot "
                                                     "connect"), child.stderr_lines
    assert any(" ERROR " in line for line in child.stderr_lines), child.stderr_lines
    assert not [line for line in child.stdout_lines if line.strip()], child.stdout_lines


def test_generated_acl_refuses_impersonation_while_the_mission_runs(procs, tmp_path) -> None:
    users, access = passwords(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    acl = tmp_path / "acl.json5"
    gen = procs.python("-m", "muster", "deploy", "acl", SMOKE, "--users", "--listen", endpoint,
                       "--dictionary-file", str(users), "--json", str(acl), name="deploy acl")
    assert gen.wait(30) == 0, gen.output()
    start_router(procs, "--config", str(acl))

    def creds(node: str) -> list[str]:
        return list(access[node].argv())

    sink = Sink(bus("observer", endpoint, access["monitor"]))  # reads as the monitor does
    try:
        procs.python("-m", "muster", "monitor", "--mission", SMOKE, "--connect", endpoint,
                     "--run-dir", str(tmp_path / "run"), *creds("monitor"),
                     ready=r"^MONITOR_READY", timeout=30, name="monitor")
        for r in ("r1", "r2", "r3"):
            procs.python("-m", "muster", "agent", "--id", r, "--mission", SMOKE, "--connect",
                         endpoint, *creds(r), ready=r"^AGENT_LISTENING", timeout=30, name=r)
        procs.python("-m", "muster", "world", SMOKE, "--connect", endpoint, "--speed", "5",
                     *creds("world"), ready=r"^WORLD_READY", timeout=30, name="world")
        sink.until(lambda: any(isinstance(b, m.Status) and b.robot == "r1" for _, b in sink.got),
                   "status of r1 (legitimate traffic)")
        # r1's credentials: a bid and a join as r2, a command to r2's body, a task event as
        # the world; and a token as r2.
        impersonate(sink, endpoint, access["r1"], "r1", "r2", [
            m.Bid(task="t1", auction_id=FORGED, role=0, cost=0.0),
            m.Join(task="t1", auction_id=FORGED, role=0, ready=True),
            m.Command(robot="r2", kind="stop", target=FORGED)])
        impersonate(sink, endpoint, access["r1"], "r1", "world", [
            m.TaskEvent(task=TASKS[-1], state="achieved", progress=1.0, detail=FORGED)])
        assert sink.forged() == []  # the router dropped every one
        sink.until(lambda: sink.achieved() == set(TASKS), "every task achieved", timeout=120)
    finally:
        sink.bus.close()
    assert sink.forged() == []


def test_up_secure_runs_the_mission_with_per_process_credentials(procs, tmp_path) -> None:
    run_dir = tmp_path / "run"
    run = finish(start_up(procs, run_dir, SMOKE, "--secure", "--speed", "10"), run_dir)
    assert run.rc == 0 and run.summary["achieved"], run.output
    secure = run_dir / "secure"
    for f in secure.iterdir():
        assert stat.S_IMODE(f.stat().st_mode) == 0o600, f
    assert "access_control" in (secure / "router.json5").read_text()
    for p in run.table["processes"]:
        if p["role"] in ("agent", "world", "monitor"):
            argv = p["argv"]
            assert argv[argv.index("--user") + 1] == p["name"], argv


def test_mutual_tls_with_certificate_names_as_acl_subjects(procs, tmp_path) -> None:
    certs = tmp_path / "tls"
    ca = make_ca(certs)
    for name in ("router", "r1", "monitor"):
        make_cert(certs, name)
    make_ca(tmp_path / "rogue", "rogue-ca")
    intruder_cert, intruder_key = make_cert(tmp_path / "rogue", "r1")  # right CN, wrong CA
    port = free_port()
    acl = tmp_path / "acl.json5"
    gen = procs.python("-m", "muster", "deploy", "acl", SMOKE, "--tls-subjects", "--listen",
                       f"tls/127.0.0.1:{port}", "--json", str(acl), name="deploy acl")
    assert gen.wait(30) == 0, gen.output()
    start_router(procs, "--config", str(acl), "--tls-ca", str(ca),
                 "--tls-cert", str(certs / "router.pem"), "--tls-key", str(certs / "router.key"))
    endpoint = f"tls/localhost:{port}"  # the name the router's certificate carries

    def tls(name: str) -> ZenohAccess:
        return ZenohAccess(tls_ca=ca, tls_cert=certs / f"{name}.pem",
                           tls_key=certs / f"{name}.key")

    for refused in (ZenohAccess(tls_cert=certs / "r1.pem", tls_key=certs / "r1.key"),  # no CA
                    ZenohAccess(tls_ca=ca),  # no certificate of its own
                    ZenohAccess(tls_ca=ca, tls_cert=intruder_cert, tls_key=intruder_key)):
        with pytest.raises(BusError, match="cannot connect"):
            bus("r1", endpoint, refused)
    sink = Sink(bus("observer", endpoint, tls("monitor")))
    try:
        impersonate(sink, endpoint, tls("r1"), "r1", "r2", [
            m.Bid(task="t1", auction_id=FORGED, role=0, cost=0.0)])
        assert sink.forged() == []
        # Another host's router over TLS (deploy/router-tls.json5), a client of it: its
        # traffic crosses the router link (CN "router": the ACL's router subject).
        local = f"tcp/127.0.0.1:{free_port()}"
        cfg = deploy_config("router-tls.json5", tmp_path, {
            "/etc/muster/tls/": f"{certs}/", "tls/host-a.example:7448": endpoint,
            "tls/0.0.0.0:7448": f"tls/127.0.0.1:{free_port()}", "tcp/127.0.0.1:7447": local})
        start_router(procs, "--config", str(cfg))
        with ZenohBus("r1", "smoke", local) as far:
            assert far.wait_subscribers(KEYS.status("r1"), "status", timeout=10.0)
            far.publish(m.Status(robot="r1", x=0.0, y=0.0, theta=0.0, battery=1.0,
                                 state="idle", strategy="dptss"))
            sink.until(lambda: any(isinstance(b, m.Status) for _, b in sink.got),
                       "the status from the other host")
    finally:
        sink.bus.close()

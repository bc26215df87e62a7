"""The deploy/ recipes run as written (issue 16): each systemd unit's ExecStart line and each
compose service's command, started here against a router on 127.0.0.1 until the mission is
achieved. No systemd or docker is needed: only the install paths, the endpoints and the
variables a host would give are substituted (below), and anything left unsubstituted fails.

Install layout the recipes assume (deploy/README.md): muster in /usr/local/lib/muster/venv,
the mission and the router config in /etc/muster, run directories in /var/lib/muster, logs in
/var/log/muster; in compose, the router is the service `router`.
"""

from __future__ import annotations

import json
import re
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import zenoh

from monitor.events import read_events
from monitor.invariants import check
from missions.loader import load_mission
from tests.helpers.eventlog import EventTail, kinds
from tests.helpers.procs import REPO, Child, ProcessGroup, free_endpoint

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(180)]

DEPLOY = REPO / "deploy"
UNITS = DEPLOY / "systemd"
MISSION = REPO / "missions" / "smoke.toml"
SPEED = "10"
READY = {"router": r"^ROUTER_READY", "monitor": r"^MONITOR_READY",
         "agent": r"^AGENT_LISTENING", "world": r"^WORLD_READY"}


@dataclass
class Service:
    name: str
    argv: list[str]
    after: list[str]


@dataclass
class Host:
    """Where a test puts what a host keeps in /etc/muster, /var/lib/muster, /var/log/muster."""

    etc: Path
    state: Path
    logs: Path
    router: str

    @classmethod
    def make(cls, tmp: Path) -> "Host":
        host = cls(tmp / "etc", tmp / "state", tmp / "logs", free_endpoint())
        for d in (host.etc, host.state, host.logs):
            d.mkdir()
        shutil.copy(MISSION, host.etc / "mission.toml")
        cfg = zenoh.Config.from_file(str(DEPLOY / "router.json5"))  # as an operator edits it
        cfg.insert_json5("listen/endpoints", json.dumps([host.router]))
        cfg.insert_json5("connect/endpoints", "[]")
        (host.etc / "router.json5").write_text(str(cfg))
        return host

    def paths(self, word: str) -> list[str]:
        if word.endswith("/bin/muster") or word == "muster":
            return [sys.executable, "-m", "muster"]
        for real, here in (("/etc/muster", self.etc), ("/var/lib/muster", self.state),
                           ("/var/log/muster", self.logs)):
            word = word.replace(real, str(here))
        for ep in ("tcp/router:7447", "tcp/0.0.0.0:7447"):  # compose's network
            word = word.replace(ep, self.router)
        return [word]


def unit_file(path: Path) -> dict[str, list[str]]:
    """KEY -> values of a systemd unit (every section; repeated keys accumulate)."""
    out: dict[str, list[str]] = {}
    for line in path.read_text().splitlines():
        if "=" in line and not line.startswith(("#", ";", "[")):
            key, _, value = line.partition("=")
            out.setdefault(key.strip(), []).append(value.strip())
    return out


def unit_service(host: Host, path: Path, instance: str = "") -> Service:
    """The unit's ExecStart as systemd would run it: Environment=, then EnvironmentFile=,
    ${NAME} and %i expanded."""
    unit = unit_file(path)
    env: dict[str, str] = {}
    for assignments in unit.get("Environment", []):
        env.update(a.split("=", 1) for a in shlex.split(assignments))
    for name in unit.get("EnvironmentFile", []):
        file = Path(host.paths(name.lstrip("-"))[0])
        for line in file.read_text().splitlines() if file.exists() else []:
            if "=" in line and not line.startswith("#"):
                env.update([line.split("=", 1)])
    (exec_start,) = unit["ExecStart"]
    words = [re.sub(r"\$\{(\w+)\}", lambda m: env[m[1]], w.replace("%i", instance))
             for w in shlex.split(exec_start)]
    after = [a.removesuffix(".service") for a in " ".join(unit.get("After", [])).split()
             if a.startswith("muster-")]
    return Service(path.stem.replace("@", "-" + instance), expand(host, words), after)


def expand(host: Host, words: list[str]) -> list[str]:
    argv = [part for w in words for part in host.paths(w)]
    left = [w for w in argv if "$" in w or "%" in w]
    assert not left, f"unsubstituted in {argv}: {left}"
    return argv


def compose_services(host: Host, path: Path, env: dict[str, str]) -> list[Service]:
    """Each service's command and depends_on (the file keeps both on one line each, as JSON
    flow lists, so no YAML library is needed); ${NAME:-default} as compose interpolates it."""
    services: list[Service] = []
    in_services = False
    for line in path.read_text().splitlines():
        if line.startswith("services:"):
            in_services = True
        elif in_services and re.match(r"^  (\w[\w-]*):\s*$", line):
            services.append(Service(line.strip().rstrip(":"), [], []))
        elif in_services and (m := re.match(r"^    (command|depends_on):\s*(\[.*\])\s*$", line)):
            items = json.loads(re.sub(r"(\w[\w-]*)", r'"\1"', m[2]) if m[1] == "depends_on"
                               else m[2])
            if m[1] == "command":
                words = [re.sub(r"\$\{(\w+):-([^}]*)\}", lambda v: env.get(v[1], v[2]), w)
                         for w in items]
                services[-1].argv = expand(host, words)
            else:
                services[-1].after = items
    return services


def run_until_achieved(procs: ProcessGroup, services: list[Service], run_dir: Path) -> None:
    """Start the services in their order (each after those it names, once they are ready),
    wait for the monitor's run_end; every process then exits 0 on SIGTERM."""
    started: dict[str, Child] = {}
    pending = list(services)
    while pending:
        ready = [s for s in pending if all(a in started for a in s.after)]
        assert ready, f"no service can start: {[(s.name, s.after) for s in pending]}"
        for s in ready:
            started[s.name] = procs.spawn(s.argv, name=s.name)
        for s in ready:  # started together, then waited for
            started[s.name].wait_for(READY[s.argv[3]], 60)
            pending.remove(s)
    log = EventTail(run_dir / "events.jsonl")
    end = log.wait(lambda ev: kinds(ev, "run_end"), 90, "the mission's end",
                   list(started.values()))[0]
    assert end["achieved"] is True, end
    for child in started.values():
        child.terminate()
    assert {n: c.wait(15) for n, c in started.items()} == {n: 0 for n in started}
    assert check(read_events(run_dir / "events.jsonl"), load_mission(MISSION)) == []


def test_systemd_units_run_a_mission(procs, tmp_path) -> None:
    host = Host.make(tmp_path)
    (host.etc / "muster.env").write_text(
        (UNITS / "muster.env").read_text().replace("tcp/127.0.0.1:7447", host.router)
        .replace("MUSTER_SPEED=1", f"MUSTER_SPEED={SPEED}"))
    robots = [r.id for r in load_mission(MISSION).robots]
    services = [unit_service(host, UNITS / f"muster-{u}.service")
                for u in ("router", "monitor", "world")]
    # Robot hosts start independently of the world's units; here, before the world.
    agents = [unit_service(host, UNITS / "muster-agent@.service", r) for r in robots]
    services[2].after += [a.name for a in agents]
    run_until_achieved(procs, services[:2] + agents + services[2:], host.state / "run")
    assert sorted(p.name for p in host.logs.iterdir()) == [f"{r}.log" for r in robots]


def test_compose_services_run_a_mission(procs, tmp_path) -> None:
    host = Host.make(tmp_path)
    services = compose_services(host, DEPLOY / "compose.yaml", {"MUSTER_SPEED": SPEED})
    assert [s.name for s in services] == ["router", "monitor", "r1", "r2", "r3", "world"]
    assert sorted(s.argv[s.argv.index("--id") + 1] for s in services if "--id" in s.argv) \
        == sorted(r.id for r in load_mission(MISSION).robots)  # the whole team
    run_until_achieved(procs, services, host.state / "compose")

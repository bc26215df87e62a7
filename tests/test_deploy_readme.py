"""deploy/README.md's secured recipe runs as written (paths and ports made the test's own)."""

from __future__ import annotations

import re
import shlex

import pytest

from tests.helpers.procs import REPO, free_port

pytestmark = [pytest.mark.zenoh, pytest.mark.timeout(120)]


def recipe() -> list[list[str]]:
    text = (REPO / "deploy" / "README.md").read_text()
    block = re.search(r"```sh secure\n(.*?)```", text, re.S)
    assert block, "deploy/README.md lost its ```sh secure block"
    return [shlex.split(line) for line in block.group(1).splitlines() if line.strip()]


def test_the_secured_recipe_generates_a_config_a_router_starts_with(procs, tmp_path) -> None:
    port = free_port()
    (gen, router, agent) = [[w.replace("/etc/muster", str(tmp_path))
                             .replace("tcp/0.0.0.0:7447", f"tcp/127.0.0.1:{port}")
                             for w in cmd] for cmd in recipe()]
    (tmp_path / "users.txt").write_text("r1:pw\n")
    assert gen[:3] == ["muster", "deploy", "acl"] and router[:2] == ["muster", "router"]
    assert agent[:2] == ["muster", "agent"] and "--password-file" in agent
    done = procs.python("-m", *gen)
    assert done.wait(30) == 0, done.output()
    child = procs.python("-m", *router, ready=r"^ROUTER_READY (\S+)", timeout=20)
    assert child.match.group(1) == f"tcp/127.0.0.1:{port}"

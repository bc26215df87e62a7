"""`muster up --secure`: per-process credentials and the mission's generated ACL (issue 16).

Into `<run>/secure/` (0700): a random password per node (`<node>.password`, 0600), the router's
users file (`users.txt`, lines user:password, 0600) and its config (`router.json5`: the ACL of
muster/acl.py, default deny, with user/password authentication). Every process of the run then
connects as itself: a robot as its id, the world as `world`, the monitor as `monitor`, the
launcher as `operator`; a process that claims another's keys is refused by the router.
The operator's tools that reach a running run later (`muster watch/status/kill/revive`) find
its password in the same directory (`operator_access`).
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Sequence
from pathlib import Path

from .acl import OPERATOR_NAME, access_control, members, render, router_document
from .zenoh_access import ZenohAccess

SECURE_DIR = "secure"


def password_path(run_dir: Path, node: str) -> Path:
    """Where a secured run keeps `node`'s password."""
    return run_dir / SECURE_DIR / f"{node}.password"


def operator_access(run_dir: Path) -> ZenohAccess:
    """How an operator's tool connects to the run in `run_dir`: as `operator` with the run's
    password when the run is secured (its password file exists), plainly otherwise."""
    path = password_path(run_dir, OPERATOR_NAME)
    return ZenohAccess(user=OPERATOR_NAME, password_file=path) if path.exists() \
        else ZenohAccess()


def _write_private(path: Path, text: str) -> None:
    """Write `text` to a new file readable by its owner only (created 0600, never wider)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(text)


class SecureRun:
    """The credentials of one secured run; `access(node)` is what that node connects with."""

    def __init__(self, run_dir: Path, mission_id: str, robots: Sequence[str]) -> None:
        self.dir = run_dir / SECURE_DIR
        self.dir.mkdir(mode=0o700, parents=True, exist_ok=True)
        names = [m.name for m in members(robots)]
        self.passwords = {n: secrets.token_urlsafe(24) for n in names}
        for name, password in self.passwords.items():
            _write_private(self.password_file(name), password + "\n")
        users = self.dir / "users.txt"
        _write_private(users, "".join(f"{n}:{p}\n" for n, p in self.passwords.items()))
        acl = access_control(mission_id, list(robots))
        # Listen endpoints come from the launcher's --listen; the file carries none.
        doc = router_document(acl, listen=[], dictionary_file=str(users))
        self.router_config = self.dir / "router.json5"
        _write_private(self.router_config, render(doc, f"muster up --secure: mission "
                                                       f"{mission_id!r}"))

    def password_file(self, node: str) -> Path:
        return password_path(self.dir.parent, node)

    def access(self, node: str) -> ZenohAccess:
        """The options `node` connects with (the launcher and its tools: the operator)."""
        name = node if node in self.passwords else OPERATOR_NAME
        return ZenohAccess(user=name, password_file=self.password_file(name))

    def router_argv(self) -> tuple[str, ...]:
        return ("--config", str(self.router_config))

"""How a muster process reaches Zenoh securely: `--config`, `--user`, `--password-file` and
`--tls-ca/--tls-cert/--tls-key` (issue 16), shared by `muster agent|world|monitor|router`.

`base_config` is the one place these options become a zenoh.Config; the bus and the router
then add muster's own settings on top (protocol/zenoh_config.py: mode, endpoints, lease,
multicast and shared memory off). Zenoh setting names: docs/zenoh.md §11.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import typer

from .errors import UsageError


@dataclass(frozen=True)
class ZenohAccess:
    """The Zenoh options of one process (all optional: none gives plain TCP, no credentials)."""

    config: Path | None = None
    user: str | None = None
    password_file: Path | None = None
    tls_ca: Path | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None

    def argv(self) -> tuple[str, ...]:
        """The same options as command-line arguments (for a child process)."""
        out: list[str] = []
        for flag, value in (("--config", self.config), ("--user", self.user),
                            ("--password-file", self.password_file), ("--tls-ca", self.tls_ca),
                            ("--tls-cert", self.tls_cert), ("--tls-key", self.tls_key)):
            if value is not None:
                out += [flag, str(value)]
        return tuple(out)


def config_option() -> Any:
    return typer.Option(None, "--config", "-c", help="Zenoh JSON5 config file as the base; "
                        "muster's own settings and the options below are applied on top.")


def user_option() -> Any:
    return typer.Option(None, "--user", help="Username for the router's user/password "
                        "authentication (with --password-file).")


def password_file_option() -> Any:
    return typer.Option(None, "--password-file", help="File holding the password of --user "
                        "(its first line; keep it 0600).")


def tls_ca_option() -> Any:
    return typer.Option(None, "--tls-ca", help="PEM CA certificate that signs the router's "
                        "certificate (for tls/ endpoints).")


def tls_cert_option() -> Any:
    return typer.Option(None, "--tls-cert", help="PEM certificate of this process (mutual "
                        "TLS; its common name is its ACL subject), with --tls-key.")


def tls_key_option() -> Any:
    return typer.Option(None, "--tls-key", help="PEM private key of --tls-cert.")


def access(config: Optional[Path], user: Optional[str], password_file: Optional[Path],
           tls_ca: Optional[Path], tls_cert: Optional[Path],
           tls_key: Optional[Path]) -> ZenohAccess:
    """The options as given on a command line, checked (UsageError: which flag, why)."""
    if (user is None) != (password_file is None):
        raise UsageError("--user and --password-file go together")
    if (tls_cert is None) != (tls_key is None):
        raise UsageError("--tls-cert and --tls-key go together")
    for flag, path in (("--config", config), ("--password-file", password_file),
                       ("--tls-ca", tls_ca), ("--tls-cert", tls_cert), ("--tls-key", tls_key)):
        if path is not None and not path.is_file():
            raise UsageError(f"{flag} {path}: no such file")
    return ZenohAccess(config, user, password_file, tls_ca, tls_cert, tls_key)


def base_config(acc: ZenohAccess, *, router: bool = False) -> "zenoh.Config | None":
    """The zenoh.Config these options describe (None when there are none).

    A router presents --tls-cert on its listen endpoints and on its links to other routers,
    and asks for clients' certificates when it also has --tls-ca (mutual TLS); a client
    presents it to its router. Raises UsageError for an unreadable or invalid file."""
    import zenoh

    if acc == ZenohAccess():
        return None
    try:
        cfg = zenoh.Config.from_file(str(acc.config)) if acc.config else zenoh.Config()
    except zenoh.ZError as exc:
        raise UsageError(f"--config {acc.config}: {_short(exc)}") from None
    for path, value in _settings(acc, router).items():
        try:
            cfg.insert_json5(path, json.dumps(value))
        except zenoh.ZError as exc:
            raise UsageError(f"{path}: {_short(exc)}") from None
    return cfg


def _settings(acc: ZenohAccess, router: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if acc.user is not None and acc.password_file is not None:
        out["transport/auth/usrpwd/user"] = acc.user
        out["transport/auth/usrpwd/password"] = _password(acc.password_file)
    tls = "transport/link/tls/"
    if acc.tls_ca is not None:
        out[tls + "root_ca_certificate"] = str(acc.tls_ca.resolve())
    if acc.tls_cert is not None and acc.tls_key is not None:
        cert, key = str(acc.tls_cert.resolve()), str(acc.tls_key.resolve())
        out[tls + "connect_certificate"], out[tls + "connect_private_key"] = cert, key
        if router:
            out[tls + "listen_certificate"], out[tls + "listen_private_key"] = cert, key
        out[tls + "enable_mtls"] = acc.tls_ca is not None or not router
    return out


def _password(path: Path) -> str:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise UsageError(f"--password-file {path}: {exc.strerror or exc}") from None
    if not lines or not lines[0].strip():
        raise UsageError(f"--password-file {path}: empty (the password is its first line)")
    return lines[0].strip()


def _short(exc: BaseException) -> str:
    text = str(exc)
    cut = text.find(" at /")
    return text[:cut] if cut > 0 else text

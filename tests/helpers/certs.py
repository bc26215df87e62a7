"""Test certificates made with openssl: one CA, a certificate per name (CN = the name).

Every certificate carries SAN DNS:localhost, IP:127.0.0.1, so the router's is valid for a client
connecting to tls/localhost:PORT (zenoh checks the name on connect, docs/zenoh.md §11)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

OPENSSL = shutil.which("openssl") or "/usr/bin/openssl"


def _run(*args: str, cwd: Path) -> None:
    subprocess.run([OPENSSL, *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def make_ca(out: Path, name: str = "muster-test-ca") -> Path:
    """A self-signed CA in `out` (ca.pem, ca.key); returns ca.pem."""
    out.mkdir(parents=True, exist_ok=True)
    _run("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
         "-keyout", "ca.key", "-out", "ca.pem", "-days", "2", "-subj", f"/CN={name}", cwd=out)
    return out / "ca.pem"


def make_cert(ca_dir: Path, name: str) -> tuple[Path, Path]:
    """A certificate for `name` signed by the CA in `ca_dir`; returns (cert, key)."""
    ext = ca_dir / f"{name}.ext"
    ext.write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n"
                   "extendedKeyUsage=serverAuth,clientAuth\n")
    _run("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
         "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}", cwd=ca_dir)
    _run("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
         "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile", ext.name,
         cwd=ca_dir)
    return ca_dir / f"{name}.pem", ca_dir / f"{name}.key"

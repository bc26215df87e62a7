"""What `pip install .` (not only an editable install) carries: every package of the repository
and each of its subpackages (agent.strategies, muster.sim, ...)."""

from __future__ import annotations

import tomllib
from pathlib import Path

from setuptools import find_packages

ROOT = Path(__file__).resolve().parents[1]
TOP = ("protocol", "missions", "agent", "world", "monitor", "muster")


def test_every_package_and_subpackage_is_installed():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    include = conf["packages"]["find"]["include"]
    installed = set(find_packages(where=str(ROOT), include=include))
    on_disk = {str(p.parent.relative_to(ROOT)).replace("/", ".")
               for top in TOP for p in (ROOT / top).rglob("__init__.py")}
    assert on_disk and on_disk <= installed
    assert {"agent.strategies", "muster.sim"} <= installed
    assert not {p for p in installed if p.split(".")[0] not in TOP}  # (no tests, no data)

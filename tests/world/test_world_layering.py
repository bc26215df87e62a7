"""The world imports protocol and missions only, never agent/, monitor/ or muster/ (DESIGN §2)."""

from __future__ import annotations

import ast
from pathlib import Path

WORLD = Path(__file__).resolve().parents[2] / "world"
FORBIDDEN = ("agent", "monitor", "muster")


def test_world_never_imports_agent_monitor_or_muster():
    bad = []
    for path in sorted(WORLD.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            bad += [f"{path.name}: {n}" for n in names if n.split(".")[0] in FORBIDDEN]
    assert not bad

"""What an agent process imports: every robot is a process of its own, so each heavy library it
loads costs start-up CPU and private memory thirty or a hundred times over."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("numpy", "pymunk", "textual", "matplotlib", "ortools")

# What `muster agent` imports on its way to running (the CLI, the command, the runtime and its
# bus), and a mission loaded with its fleet spread over the arena.
PROBE = """
import json, sys
import muster.cli, muster.cmd_agent, agent.runtime, protocol.zenoh_bus
from missions.generate import random_mission
from missions.dump import dumps_mission
from missions.loader import loads_mission
loads_mission(dumps_mission(random_mission(12, 6, seed=1)))
print(json.dumps([m for m in %r if m in sys.modules]))
""" % (HEAVY,)


def test_an_agent_process_loads_none_of_the_heavy_libraries() -> None:
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True,
                         text=True, timeout=60, check=True).stdout
    assert json.loads(out) == []

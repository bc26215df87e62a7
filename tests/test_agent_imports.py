"""What an agent process imports: every robot is a process of its own, so each heavy library it
loads costs start-up CPU and private memory thirty or a hundred times over."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# networkx is loaded only for what needs it (explaining a cycle, matching roles that share
# robots); the generated missions below need neither.
HEAVY = ("numpy", "pymunk", "textual", "matplotlib", "ortools", "networkx")

# What `muster agent` imports on its way to running (the CLI built for that command, the
# command, the runtime and its bus), a mission loaded with its fleet spread over the arena, and
# a decision core classifying its tasks and planning for its team (a team this size plans
# without arrays: agent/list_schedule.py).
PROBE = """
import json, sys
import muster.cli
muster.cli.build("agent")
import muster.cmd_agent, agent.runtime, protocol.zenoh_bus
from agent.core import DecisionCore
from missions.generate import random_mission
from missions.dump import dumps_mission
from missions.loader import loads_mission
m = loads_mission(dumps_mission(random_mission(40, 20, seed=1)))
core = DecisionCore(m, "r1")
core.cls.eligible()
core.b.alive |= {r.id for r in m.robots}
from agent.lookahead import compute_plan
assert compute_plan(core.b, core.cls, 0.0, 8).tasks  # a look-ahead of the whole team
heavy = [m for m in %r if m in sys.modules]
commands = sorted(m for m in sys.modules if m.startswith("muster.cmd_"))
print(json.dumps([heavy, commands]))
""" % (HEAVY,)


def test_an_agent_process_loads_none_of_the_heavy_libraries() -> None:
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True,
                         text=True, timeout=60, check=True).stdout
    heavy, commands = json.loads(out)
    assert heavy == []
    assert commands == ["muster.cmd_agent"]  # not the bench, mission, report... modules

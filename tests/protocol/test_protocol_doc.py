"""docs/protocol.md's conversation tables cannot drift from the code either: the coalition
states (agent.coalition.TRANSITIONS), the task states each role puts in its snapshots, and the
timers with their values (agent.strategy.CoreConfig, agent.runtime.RuntimeConfig)."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

from agent.coalition import TRANSITIONS
from agent.runtime import RuntimeConfig
from agent.strategy import CoreConfig
from monitor.state import TASK_STATES as MONITOR_STATES
from protocol.messages import TASK_BELIEF_STATES, TASK_EVENT_STATES
from world.tasks import TRANSITIONS as WORLD_TRANSITIONS

DOC = (Path(__file__).resolve().parents[2] / "docs" / "protocol.md").read_text(encoding="utf-8")


def rows(after: str) -> list[list[str]]:
    """The cells of the first table after `after` (header and rule lines left out)."""
    tail = DOC[DOC.index(after):].split("\n")
    start = next(i for i, line in enumerate(tail) if line.startswith("|"))
    out = []
    for line in tail[start + 2:]:
        if not line.startswith("|"):
            break
        out.append([c.strip() for c in line.strip().strip("|").split("|")])
    return out


def names(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def test_coalition_transitions_are_the_agents_table() -> None:
    doc = {names(state)[0]: names(to) for state, to, _ in rows("<!-- coalition-transitions -->")}
    assert doc == {state: list(to) for state, to in TRANSITIONS.items()}


def test_task_states_per_role_are_what_each_role_sends() -> None:
    doc = {role: names(values) for role, values, _ in rows("### 10.1 Task states")}
    assert doc == {role: list(v) for role, v in TASK_BELIEF_STATES.items()}
    live = set(TRANSITIONS) - {"done", "disbanded"}
    assert set(TASK_BELIEF_STATES["agent"]) == live | {"free", "achieved"}  # agent.core.snapshot
    assert set(TASK_BELIEF_STATES["world"]) == {"pending", *WORLD_TRANSITIONS.values()}
    assert set(TASK_BELIEF_STATES["world"]) <= {"pending", *TASK_EVENT_STATES}
    assert set(TASK_BELIEF_STATES["monitor"]) == set(MONITOR_STATES)


def test_timers_are_the_configured_ones() -> None:
    doc = {names(name)[0]: (float(value), unit) for name, value, unit, *_ in
           rows("### 15.8 Timers")}
    from agent.strategies.dptss import DptssOptions

    core = {f.name: f.default for f in fields(CoreConfig)}
    core.update({f.name: f.default for f in fields(DptssOptions)})  # (the dptss rows)
    runtime = {f.name: f.default for f in fields(RuntimeConfig)}
    for name, (value, unit) in doc.items():
        config = runtime if unit == "wall s" else core
        if name == "tick_period":  # the runtime's periodic tick is sim time
            config = runtime
        assert name in config, name
        assert config[name] == value, name
    assert {"auction_timeout", "award_timeout", "join_repeat", "recruit_timeout"} <= set(doc)

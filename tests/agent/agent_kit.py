"""Small hand-made missions and helpers for the decision-core tests."""

from __future__ import annotations

from agent.core import DecisionCore
from agent.events import PeerJoined, Publish, Start
from agent.strategy import CoreConfig
from missions.loader import loads_mission
from protocol.messages import Body

QUIET = CoreConfig(status_period=0.0, status_on_change=False)


def dwell_mission(tasks: str, fleet: str = "a = 2\nb = 1", extra_types: str = "") -> object:
    """A zero-travel mission: robot types `a` (cap x) and `b` (cap y), tasks given as TOML."""
    text = f"""
[mission]
id = "t"
zero_travel = true
[arena]
size = [10, 10]
[robot_types.a]
capabilities = {{x = 1.0}}
[robot_types.b]
capabilities = {{y = 1.0}}
{extra_types}
[fleet]
{fleet}
{tasks}
"""
    return loads_mission(text)


def task(tid: str, caps: str, n: int, dur: float, deps: tuple[str, ...] = ()) -> str:
    d = ", ".join(f'"{x}"' for x in deps)
    return (f'[[tasks]]\nid = "{tid}"\ntype = "dwell"\nreqcap = ["{caps}"]\nreqno = {n}\n'
            f"duration = {dur}\ndeps = [{d}]\n")


def started_core(mission, robot: str, strategy: str = "dptss",
                 config: CoreConfig = QUIET, options: object = None
                 ) -> tuple[DecisionCore, list]:
    """A core that saw every robot join and started at t=0; returns it and its first actions."""
    core = DecisionCore(mission, robot, strategy, config, options=options)
    for r in mission.robots:
        if r.id != robot:
            core.handle(PeerJoined(0.0, r.id))
    return core, core.handle(Start(0.0))


def bodies(actions: list, kind: type | None = None) -> list[Body]:
    out = [a.body for a in actions if isinstance(a, Publish)]
    return [b for b in out if kind is None or isinstance(b, kind)]

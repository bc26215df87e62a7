"""Reading what people give the commands: mission files (TOML or PSPLIB .sm), --kill specs."""

from __future__ import annotations

import re
from pathlib import Path

from missions.errors import MissionError, Problem
from missions.fleet import with_fleet_size
from missions.loader import load_mission
from missions.model import Mission
from missions.psplib import parse_sm, to_mission

from .errors import UsageError

_KILL_RE = re.compile(r"^(?P<robot>[A-Za-z0-9_][A-Za-z0-9_.\-]*)@(?P<t>\d+(\.\d*)?|\.\d+)$")


def load_any(path: str, robots: int | None = None) -> Mission:
    """A mission from a TOML file or a PSPLIB .sm instance, optionally resized (--robots N)."""
    p = Path(path)
    if p.suffix == ".sm":
        mission = to_mission(parse_sm(path))
    else:
        mission = load_mission(path)
    if robots is not None:
        if robots < 1:
            raise UsageError(f"--robots: expected a positive number of robots, got {robots}")
        mission = with_fleet_size(mission, robots)
    return mission


def parse_kills(specs: list[str], mission: Mission) -> tuple[tuple[str, float], ...]:
    """`ROBOT@SECONDS` specs, checked against the fleet."""
    out = []
    for spec in specs:
        m = _KILL_RE.match(spec.strip())
        if not m:
            raise UsageError(f"--kill {spec!r}: expected ROBOT@SECONDS, e.g. r3@12.5")
        robot = m.group("robot")
        if robot not in mission.robot_by_id:
            known = ", ".join(r.id for r in mission.robots[:8])
            raise UsageError(f"--kill {spec!r}: no robot {robot!r} in the fleet ({known}"
                             f"{', ...' if len(mission.robots) > 8 else ''})")
        out.append((robot, float(m.group("t"))))
    return tuple(out)


def parse_sizes(text: str, minimum: int, example: str) -> list[int]:
    """`--robots 10,30,50`: fleet sizes of a benchmark, each at least `minimum`."""
    try:
        sizes = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"--robots {text!r}: expected sizes like {example}") from None
    if not sizes or any(n < minimum for n in sizes):
        raise UsageError(f"--robots {text!r}: every size must be at least {minimum}")
    return sizes


def check_strategy(strategy: str) -> str:
    """`--strategy NAME`: one of the registered strategies (agent.strategies)."""
    from agent import strategies

    if strategy not in strategies.names():
        raise UsageError(f"--strategy {strategy!r}: expected one of "
                         f"{', '.join(strategies.names())}")
    return strategy


def check_file(path: str, what: str = "file") -> None:
    if not Path(path).exists():
        raise MissionError([Problem(path, what, "no such file")])

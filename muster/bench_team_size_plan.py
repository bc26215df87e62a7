"""What `muster bench team-size` runs, from its flags: the mission, the team sizes, the
strategies with their options, the seeds. Every flag is checked here before anything runs
(exit 2 naming it), every team of every seed built once so that a size the mission cannot
have, or a floor too small for the team, stops the bench before its first run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from missions.errors import MissionError
from missions.fleet import with_random_starts
from missions.model import Mission

from .bench_compare_plan import parse_strategies, resolve_all
from .errors import UsageError
from .inputs import load_any, parse_sizes
from .planned_schedule import refuse_unsolved

DEFAULT_MISSION = "missions/warehouse.toml"  # DPTSS Fig. 1: 20 items carried to the centre
DEFAULT_ROBOTS = "2,4,6,8,10,12"
DEFAULT_SEEDS = 5


@dataclass(frozen=True)
class Plan:
    """What to run: every team size, with every strategy, with every seed."""
    path: str  # the mission file, as the JSON says it
    mission: Mission
    sizes: list[int]
    strategies: list[tuple[str, Any]]  # (name, options object)
    seeds: list[int]
    jobs: int = 1  # worker processes


def load_mission(path: str) -> Mission:
    """The mission of --mission: a TOML file (a PSPLIB instance has no floor to start on)."""
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"--mission {path}: no such file")
    if p.suffix != ".toml":
        raise UsageError(f"--mission {path}: expected a .toml mission (robots need a floor "
                         "to start at random places on)")
    return load_any(path)


def check_teams(mission: Mission, sizes: list[int], seeds: list[int]) -> None:
    """Every team the bench will build, built now: a MissionError is bad input (--robots)."""
    for n in sizes:
        for s in seeds:
            try:
                with_random_starts(mission, n, s)
            except MissionError as exc:
                raise UsageError(f"--robots {n}: {str(exc).splitlines()[0]}") from None


def make_plan(mission: str, robots: str, seeds: int, seed: int, strategies: str,
              opts_file: str | None, jobs: int) -> Plan:
    """Every flag checked (exit 2 naming the wrong one) before anything runs."""
    if seeds < 1:
        raise UsageError(f"--seeds {seeds}: expected at least 1")
    if jobs < 1:
        raise UsageError(f"--jobs {jobs}: expected at least 1")
    sizes = parse_sizes(robots, minimum=1, example="2,4,6")
    if len(set(sizes)) < len(sizes):
        raise UsageError(f"--robots {robots!r}: a team size is given twice")
    chosen = resolve_all(parse_strategies(strategies), opts_file)
    refuse_unsolved("team-size", chosen)
    m = load_mission(mission)
    seed_list = list(range(seed, seed + seeds))
    check_teams(m, sizes, seed_list)
    return Plan(mission, m, sizes, chosen, seed_list, jobs)

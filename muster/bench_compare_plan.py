"""What `muster bench compare` runs, from its flags: the missions (one file, or every *.toml
and *.sm of a suite), each with its optimum where one is known, the strategies with their
options, the seeds. Every flag is checked here, before anything runs (exit 2 naming it)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from missions.psplib import load_optimum_table, suite_dir

from .bench_compare_solve import check_solve_seconds, with_references
from .bench_quality import Instance, find_optimum_table, natural_key
from .errors import UsageError
from .inputs import load_any
from .strategy_cli import resolve as resolve_strategy

MISSION_RUNS = 3  # seeds per strategy on one mission (one seed is one run: no spread seen)
SUITE_RUNS = 1  # ... per instance of a suite (the instances give the spread)
SUFFIXES = (".toml", ".sm")


@dataclass(frozen=True)
class Plan:
    """What to run: every case, with every strategy, with every seed."""
    target: dict[str, str]  # {"mission": path} or {"suite": path}, as the JSON says it
    cases: list[Instance]
    strategies: list[tuple[str, Any]]  # (name, options object)
    seeds: list[int]
    jobs: int = 1  # worker processes
    # instance -> what its gap is measured against (muster.bench_compare_solve.reference)
    references: dict[str, dict] = field(default_factory=dict)
    solve_seconds: float = 0.0  # --solve-seconds (0: off; planned's solve then takes the default)


def builtin_strategies() -> list[str]:
    """The default list: the registered strategies that ship with muster."""
    from agent import strategies

    return [n for n in strategies.names() if n in strategies.BUILTIN]


def parse_strategies(text: str | None) -> list[str]:
    """`--strategies dptss,greedy`: known names, each once (None: the built-in ones)."""
    from agent import strategies

    if text is None:
        return builtin_strategies()
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UsageError(f"--strategies {text!r}: expected names like dptss,greedy")
    for name in names:
        if names.count(name) > 1:
            raise UsageError(f"--strategies {text!r}: {name!r} is given twice")
        try:
            strategies.get(name)
        except ValueError as exc:
            raise UsageError(f"--strategies {text!r}: {exc}") from None
    return names


def resolve_all(names: list[str], opts_file: str | None) -> list[tuple[str, Any]]:
    """Each strategy with its options: its table of the --strategy-opts file, else defaults."""
    out = []
    for name in names:
        try:
            out.append(resolve_strategy(name, (), opts_file))
        except UsageError as exc:
            # (an option's error names the strategy, not the file it came from)
            said = str(exc)
            raise UsageError(said if said.startswith("--strategy-opts") else
                             f"--strategy-opts {opts_file}: {said}") from None
    return out


@functools.lru_cache(maxsize=None)
def _optimum_table(directory: Path) -> dict[str, float]:
    table = find_optimum_table(directory)
    return load_optimum_table(table) if table else {}


def optimum_of(path: Path) -> float | None:
    """A PSPLIB instance's optimum (or best known) from the table beside its directory, as
    bench quality finds it (<dir>opt.sm, else <dir>hrs.sm); None for a TOML mission."""
    if path.suffix != ".sm":
        return None
    return _optimum_table(path.resolve().parent).get(path.stem)


def case_of(path: Path) -> Instance:
    """One mission file, loaded once now so that a bad one stops the bench before any run."""
    load_any(str(path))
    return Instance(path.stem, str(path), optimum_of(path))


def mission_cases(mission: str) -> list[Instance]:
    p = Path(mission)
    if not p.is_file():
        raise UsageError(f"--mission {mission}: no such file")
    return [case_of(p)]


def suite_cases(suite: str, limit: int | None) -> tuple[Path, list[Instance]]:
    """The suite's directory (a path, or j30/j60/j120 by name) and its first `limit` missions,
    *.toml and *.sm in natural order (j301_2 before j301_10)."""
    try:
        d = suite_dir(suite)
    except FileNotFoundError as exc:
        raise UsageError(f"--suite {exc}") from None
    files = sorted((f for f in d.iterdir() if f.suffix in SUFFIXES and f.is_file()),
                   key=lambda f: natural_key(f.name))
    if not files:
        raise UsageError(f"--suite {suite}: no .toml or .sm missions in {d}")
    return d, [case_of(f) for f in files[:limit]]


def make_plan(mission: str | None, suite: str | None, strategies: str | None,
              runs: int | None, seed: int, limit: int | None, jobs: int,
              opts_file: str | None, solve_seconds: float = 0.0) -> Plan:
    """Every flag checked (exit 2 naming the wrong one) before anything runs; with
    `solve_seconds` > 0, each TOML mission's reference makespan solved once."""
    if (mission is None) == (suite is None):
        raise UsageError("give one of --mission FILE or --suite DIR")
    if runs is not None and runs < 1:
        raise UsageError(f"--runs {runs}: expected at least 1")
    if limit is not None and mission is not None:
        raise UsageError(f"--limit {limit}: only with --suite (a mission is one case)")
    if limit is not None and limit < 1:
        raise UsageError(f"--limit {limit}: expected at least 1")
    if jobs < 1:
        raise UsageError(f"--jobs {jobs}: expected at least 1")
    check_solve_seconds(solve_seconds)
    chosen = resolve_all(parse_strategies(strategies), opts_file)
    if mission is not None:
        target, cases = {"mission": mission}, mission_cases(mission)
        k = MISSION_RUNS if runs is None else runs
    else:
        d, cases = suite_cases(str(suite), limit)
        target, k = {"suite": str(d)}, SUITE_RUNS if runs is None else runs
    cases, refs = with_references(cases, solve_seconds)
    return Plan(target, cases, chosen, list(range(seed, seed + k)), jobs, refs, solve_seconds)

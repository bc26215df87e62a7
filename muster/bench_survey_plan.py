"""What `muster bench survey` runs, from its flags: the fleet and subtask counts, the
strategies with their options, the seeds. Every flag is checked here, before anything runs
(exit 2 naming it); the strategy list and options are parsed as bench compare parses them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .bench_compare_plan import parse_strategies, resolve_all
from .bench_eta import expected_line, survey_minutes
from .bench_output import plural
from .errors import UsageError
from .planned_schedule import refuse_unsolved

ROBOTS, SUBTASKS, RUNS = 50, 5, 5  # SURVEY §3: 50 robots, T = {t1..t5}
# The survey's five approaches (§3.1-§3.4, and DEMIR-CF's DPTSS beside them); a name not
# registered (yet) is refused like any unknown strategy.
DEFAULT_STRATEGIES = "alliance,market,pso,qlearn,dptss"


@dataclass(frozen=True)
class SurveyPlan:
    robots: int
    subtasks: int
    strategies: list[tuple[str, Any]]  # (name, options object)
    seeds: list[int]
    jobs: int = 1


def _at_least(flag: str, value: int, low: int) -> None:
    if value < low:
        raise UsageError(f"{flag} {value}: expected at least {low}")


def make_plan(robots: int, subtasks: int, runs: int, seed: int, strategies: str | None,
              opts_file: str | None, jobs: int) -> SurveyPlan:
    """Every flag checked (exit 2 naming the wrong one) before anything runs."""
    _at_least("--robots", robots, 1)
    _at_least("--subtasks", subtasks, 1)
    if subtasks > robots:
        raise UsageError(f"--subtasks {subtasks}: more subtasks than --robots {robots} "
                         "(each needs at least one robot)")
    _at_least("--runs", runs, 1)
    _at_least("--jobs", jobs, 1)
    chosen = resolve_all(parse_strategies(strategies or DEFAULT_STRATEGIES), opts_file)
    refuse_unsolved("survey", chosen)
    return SurveyPlan(robots, subtasks, chosen, list(range(seed, seed + runs)), jobs)


def expected(plan: SurveyPlan) -> str:
    """`expected duration: about N min (how many runs)`, from muster.bench_eta."""
    n_runs, n_strats = len(plan.seeds) * len(plan.strategies), len(plan.strategies)
    how = (f"{plural(n_runs, 'run')}: {plural(n_strats, 'strateg', 'y', 'ies')} x "
           f"{plural(len(plan.seeds), 'seed')}, {plan.robots} robots, "
           + ("serial" if plan.jobs == 1 else f"{plan.jobs} workers"))
    return expected_line(survey_minutes(n_runs, plan.robots, plan.jobs), how)

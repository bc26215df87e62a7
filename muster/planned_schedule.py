"""The schedule `planned` follows, solved when none was given: the one place `muster sim`,
`muster up` and the benches turn `--strategy planned` without `schedule=FILE` into a
`muster solve` of the mission and hand the file to every robot's options.

A solve takes up to `--solve-seconds` of wall time (CP-SAT), so it says so before it starts;
the report written is `muster solve --json`'s, so a schedule solved here and one solved by hand
are the same input.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from missions.model import Mission

from .errors import UsageError

PLANNED = "planned"
DEFAULT_SOLVE_SECONDS = 30.0
SOLVE_SECONDS_HELP = ("With --strategy planned and no schedule=FILE: the time limit of the "
                      "muster solve run first (wall seconds); its schedule goes to every robot.")

Say = Callable[[str], None]


def report_of(mission: Mission, sol: Any) -> dict[str, Any]:
    """`muster solve --json`'s report of a solution (muster.solve_model.Solution)."""
    return {"mission": mission.id, "makespan": sol.makespan, "status": sol.status,
            "bound": sol.bound, "wall_seconds": sol.wall_seconds,
            "schedule": [{"task": s.task, "start": s.start, "end": s.end,
                          "robots": list(s.robots)} for s in sol.schedule],
            "objective": sol.objective, "value": sol.value, "recharges": sol.recharges}


def solve_mission(mission: Mission, seconds: float, where: str = "",
                  workers: int = 2) -> dict[str, Any]:
    """The solve report of `mission`; UsageError when the model refuses it or finds nothing
    (`where` names the mission in that line)."""
    from .cmd_solve import require_ortools

    if not seconds > 0:
        raise UsageError(f"--solve-seconds {seconds:g}: expected a positive time limit")
    require_ortools()
    from .solve_model import Unsolvable, solve  # (ortools: only once it is known to be there)

    try:
        sol = solve(mission, seconds, workers)
    except Unsolvable as exc:
        raise UsageError(f"{where or mission.id}: {exc}") from None
    if sol.status not in ("optimal", "feasible"):
        raise UsageError(f"{where or mission.id}: muster solve found no schedule for planned "
                         f"({sol.status} within {seconds:g} s)")
    return report_of(mission, sol)


def needed(strategy: str, options: Any) -> bool:
    """True when `strategy` is planned and its options name no schedule file."""
    return strategy == PLANNED and not getattr(options, "schedule", "")


def with_schedule(strategy: str, options: Any, mission: Mission, dest: Path,
                  seconds: float = DEFAULT_SOLVE_SECONDS, say: Say | None = None,
                  where: str = "") -> Any:
    """`options` unchanged, or for planned without a schedule: the mission solved once, its
    report written to `dest`, and the options with `schedule` = that file (absolute, so that
    robots started elsewhere read the same one)."""
    if not needed(strategy, options):
        return options
    from agent import strategies

    if options is None:
        options = strategies.get(PLANNED).defaults()
    if say is not None:
        say(f"planned: solving {mission.id} with muster solve (up to {seconds:g} s) ...")
    report = solve_mission(mission, seconds, where)
    if say is not None:
        say(f"planned: {report['status']} schedule, makespan {report['makespan']:g} s, "
            f"in {report['wall_seconds']:.2f} s -> {dest}")
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return dataclasses.replace(options, schedule=str(dest.resolve()))


def refuse_unsolved(bench: str, chosen: list[tuple[str, Any]]) -> None:
    """A bench that builds its missions per run (generated, resized, real processes) has no
    one mission to solve: planned without a schedule is bad input there, said in one line."""
    for name, opts in chosen:
        if needed(name, opts):
            raise UsageError(f"--strategy planned: bench {bench} makes a new mission per run, "
                             "and planned follows one muster solve schedule per mission: give "
                             "--strategy-opt schedule=FILE, or use bench compare, noise or "
                             "quality, muster sim or up, which solve it")


def per_case_options(cases: list, strategies: list[tuple[str, Any]], seconds: float,
                     where: Path, say: Say | None = None) -> dict[tuple[str, str], Any]:
    """A bench's options per (case name, strategy): planned's with its case's schedule
    (each mission solved once, on the estimates, into `where`), the others' as given. `cases`
    have `name` and `path` (muster.bench_quality.Instance)."""
    from .inputs import load_any

    out: dict[tuple[str, str], Any] = {}
    for c in cases:
        for name, opts in strategies:
            out[(c.name, name)] = with_schedule(
                name, opts, load_any(c.path), where / f"{c.name}.schedule.json", seconds,
                say=say, where=c.path) if needed(name, opts) else opts
    return out


class PlanWatch:
    """`muster up`'s execution monitoring of planned, from what the supervisor hears: once a
    task's planned robot is lost and nothing is being executed any more, the run cannot be
    achieved (nobody re-plans) and ends, saying why; the robots judge it the same way
    (agent.strategies.planned.blocked_why). A task given up is left to the stall bound, whose
    line names who gave it up."""

    def __init__(self, schedule: str, mission: Mission) -> None:
        from agent.strategies.planned import load_plan

        self.plan = load_plan(schedule, mission)

    def broken(self, watch: Any) -> str | None:
        """Why the run can no longer be achieved (None: it still can), from a
        muster.watch.RunWatch: its robots alive, tasks achieved and coalitions."""
        from agent.strategies.planned import blocked_why

        if any(not c.closed for c in watch.observer.coalitions.values()):
            return None  # (what is underway finishes first, as in muster sim)
        # (a robot not up yet is not lost: only one seen alive and gone since)
        alive = {r for r in self.plan.sequence if r in watch.alive or r not in watch.first_alive}
        why = [f"{t}: {w}" for t in self.plan.robots if t not in watch.achieved
               and (w := blocked_why(self.plan, t, alive))]
        return "; ".join(why) or None

"""`muster solve MISSION`: the centralized optimum of a mission (OR-Tools CP-SAT,
`muster.solve_model`), the reference a decentralized strategy's makespan is measured against.

ortools is optional (the `solve` extra): without it the command says how to install it, exit 2.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from .errors import EXIT_NOT_ACHIEVED, UsageError, user_errors
from .inputs import load_any

DEFAULT_SECONDS = 30.0
DEFAULT_WORKERS = 2  # (this machine has 2 cores, and other work runs on it)
INSTALL = "pip install 'muster[solve]' (or pip install ortools)"


def require_ortools() -> None:
    if importlib.util.find_spec("ortools") is None:
        raise UsageError(f"muster solve needs OR-Tools, which is not installed: {INSTALL}")


OBJECTIVES = ("makespan", "value")  # (muster.solve_model.OBJECTIVES, without importing ortools)


def check_flags(path: str, seconds: float, workers: int, objective: str = "makespan") -> None:
    if not Path(path).is_file():
        raise UsageError(f"{path}: no such file")
    if not seconds > 0:
        raise UsageError(f"--seconds {seconds:g}: expected a positive time limit in seconds")
    if workers < 1:
        raise UsageError(f"--workers {workers}: expected at least 1")
    if objective not in OBJECTIVES:
        raise UsageError(f"--objective {objective}: expected one of {', '.join(OBJECTIVES)}")


def solve_file(path: str, seconds: float, workers: int, objective: str = "makespan"
               ) -> dict[str, Any]:
    """The report of one solve (the JSON's keys); UsageError for bad input or a mission the
    model does not cover."""
    check_flags(path, seconds, workers, objective)
    require_ortools()
    from .solve_model import Unsolvable, solve  # (ortools: only once it is known to be there)

    mission = load_any(path)
    try:
        sol = solve(mission, seconds, workers, objective)
    except Unsolvable as exc:
        raise UsageError(f"{path}: {exc}") from None
    from .planned_schedule import report_of

    return report_of(mission, sol)


def print_report(report: dict[str, Any], console: Console) -> None:
    unit = " s" if report.get("objective", "makespan") == "makespan" else ""
    console.print(f"status {report['status']}, makespan {report['makespan']:g} s, "
                  f"bound {report['bound']:g}{unit}, wall {report['wall_seconds']:.2f} s, "
                  f"value {report['value']:g}, recharges {report['recharges']}",
                  markup=False, highlight=False)
    t = Table(title=f"muster solve: {report['mission']}")
    for col in ("task", "start", "end", "robots"):
        t.add_column(col, justify="left" if col in ("task", "robots") else "right")
    for s in report["schedule"]:
        t.add_row(s["task"], f"{s['start']:.2f}", f"{s['end']:.2f}", " ".join(s["robots"]))
    console.print(t)


def register(app: typer.Typer) -> None:
    @app.command("solve")
    def solve_cmd(
        mission: str = typer.Argument(..., help="Mission file (.toml) or PSPLIB instance (.sm)."),
        seconds: float = typer.Option(DEFAULT_SECONDS, "--seconds", help="Solver time limit "
                                      "in wall seconds; past it the best schedule found is "
                                      "reported as feasible, with the proven bound."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write makespan, status, "
                                                "bound, wall_seconds and the schedule here."),
        workers: int = typer.Option(DEFAULT_WORKERS, "--workers", help="CP-SAT search "
                                    "threads."),
        objective: str = typer.Option("makespan", "--objective", help="makespan: the "
                                      "shortest schedule; value: RETIRE's objective, the most "
                                      "value of optional tasks done, then the fewest "
                                      "recharges, then the shortest makespan (bound is then "
                                      "the value's)."),
    ) -> None:
        """Compute a makespan-optimal centralized schedule with OR-Tools CP-SAT (status
        optimal, or feasible at the time limit; exit 1 when infeasible or nothing found).

        Times in ticks of 0.01 s, rounded up. Battery levels (move, work, recharge to full)
        are modelled when they can matter. Skipped optional tasks are not in the schedule.
        Example: muster solve missions/smoke.toml --objective value --json s.json
        """
        console = Console()
        with user_errors():
            report = solve_file(mission, seconds, workers, objective)
        if report["status"] not in ("optimal", "feasible"):
            why = ("the constraints admit no schedule" if report["status"] == "infeasible"
                   else f"no schedule found within {seconds:g} s")
            typer.echo(f"muster solve: {report['status']}: {why}", err=True)
            raise typer.Exit(EXIT_NOT_ACHIEVED)
        if json_file:  # (first: a reader that closes stdout early must not cost the file)
            Path(json_file).write_text(json.dumps(report, indent=2) + "\n")
        print_report(report, console)

"""`muster bench retirement` (issue 15): RETIRE's Table 3 beside muster. Per scenario of Table 1
(missions.retirement): `muster solve --objective value` (status, solve seconds, participation =
the value of the optional tasks its schedule does, recharges in it) beside the paper's runtime
and activities, and each strategy's participation and recharges in one `muster sim` run of the
same mission (muster.bench_retirement_metrics), whether it did every mandatory task.

The solves run one after the other in this process (each with the solver's 2 workers: the
machine's cores); the sim runs go through `bench_runs.run_all` (`--jobs`).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from missions.retirement import SCENARIOS, retirement_mission

from .bench_compare_plan import parse_strategies, resolve_all
from .bench_output import num, plot_path, plural, write_report
from .bench_retirement_metrics import run_metrics
from .bench_runs import run_all
from .errors import UsageError, user_errors
from .planned_schedule import PLANNED
from .sim.engine import SimOptions, simulate
from .timeouts import DEFAULT_SIM_TIMEOUT

DEFAULT_SCENARIOS = "1,2,3"
DEFAULT_SECONDS = 60.0
DEFAULT_STRATEGIES = "dptss,greedy,alliance,market,utility,cbba,pso,qlearn"
SOLVE_WORKERS = 2  # (this 2-core machine)
# RETIRE Table 3: scenario -> (runtime to optimal in s, activities, bingo games, recharges)
PAPER = {1: (0.01, 7, 1, 0), 2: (0.82, 23, 2, 1), 3: (7.66, 31, 2, 1)}


def parse_scenarios(text: str) -> list[int]:
    """`--scenarios 1,3`: RETIRE Table 1's scenario numbers, each once, in the order given."""
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--scenarios {text!r}: expected numbers like 1,2,3") from None
    if not values:
        raise UsageError(f"--scenarios {text!r}: expected numbers like 1,2,3")
    for v in values:
        if v not in SCENARIOS:
            raise UsageError(f"--scenarios {text!r}: {v} is not a scenario of RETIRE Table 1 "
                             f"({', '.join(map(str, SCENARIOS))})")
    if len(set(values)) != len(values):
        raise UsageError(f"--scenarios {text!r}: a scenario is given twice")
    return values


def check_strategies(text: str) -> list[tuple[str, Any]]:
    names = parse_strategies(text)
    if PLANNED in names:
        # (planned follows a schedule: here it would replay the solver's own row)
        raise UsageError(f"--strategies {text!r}: planned follows muster solve's schedule, "
                         "which is the solver's row of this bench")
    return resolve_all(names, None)


def run_one(item: tuple[int, str, Any]) -> dict:
    """One `muster sim` run: (scenario, strategy, options) -> its row."""
    scenario, strategy, options = item
    mission = retirement_mission(scenario)
    r = simulate(mission, SimOptions(strategy=strategy, strategy_options=options,
                                     max_time=DEFAULT_SIM_TIMEOUT))
    return {"scenario": scenario, "strategy": strategy, **run_metrics(mission, r.tasks),
            "makespan": round(r.makespan, 6) if r.achieved else None,
            "wall_seconds": round(r.wall_seconds, 3)}


def _last(row: dict) -> str:
    return (f"scenario {row['scenario']} {row['strategy']}: participation "
            f"{row['participation']:g}, {plural(row['recharges'], 'recharge')}")


def solve_row(scenario: int, seconds: float) -> dict:
    from .solve_model import solve  # (ortools: imported only when the bench runs)

    mission = retirement_mission(scenario)
    users, robots, regions, _, _ = SCENARIOS[scenario]
    s = solve(mission, seconds=seconds, workers=SOLVE_WORKERS, objective="value")
    runtime, activities, bingo, recharges = PAPER[scenario]
    return {"scenario": scenario, "users": users, "robots": robots, "regions": regions,
            "solve_status": s.status, "solve_seconds": s.wall_seconds,
            "participation": s.value, "recharges": s.recharges, "solve_bound": s.bound,
            "activities": len(s.schedule), "bingo": sum(1 for x in s.schedule
                                                        if x.task.startswith("bingo-")),
            "paper_seconds": runtime, "paper_activities": activities, "paper_bingo": bingo,
            "paper_recharges": recharges}


def retirement_bench(scenarios: list[int], seconds: float, strategies: list[tuple[str, Any]],
                     jobs: int, console: Console) -> dict:
    t0 = time.perf_counter()
    results = []
    for k in scenarios:
        console.print(f"scenario {k}: muster solve --objective value (up to {seconds:g} s) ...",
                      markup=False, highlight=False)
        results.append(solve_row(k, seconds))
    work = [(k, name, opts) for k in scenarios for name, opts in strategies]
    rows = run_all(run_one, work, jobs, console, "retirement", _last)
    for r in results:
        r["strategies"] = {row["strategy"]: {key: row[key] for key in
                                             ("participation", "recharges", "achieved",
                                              "makespan")}
                           for row in rows if row["scenario"] == r["scenario"]}
    return {"scenarios": scenarios, "seconds": seconds, "jobs": jobs, "results": results,
            "wall_seconds": round(time.perf_counter() - t0, 2)}


def print_tables(report: dict, console: Console) -> None:
    t = Table(title="bench retirement: muster solve --objective value vs RETIRE Table 3",
              caption=f"solve up to {report['seconds']:g} s, {SOLVE_WORKERS} workers; "
              "u/r/reg = users/robots/regions; part = participation, rech = recharges; tasks/b = "
              "tasks scheduled (the paper's activities) / bingo games")
    for col in ("sc", "u/r/reg", "status", "solve s", "part", "rech", "tasks/b", "paper s",
                "paper t/b/r"):
        t.add_column(col, justify="right")
    for r in report["results"]:
        t.add_row(str(r["scenario"]), f"{r['users']}/{r['robots']}/{r['regions']}",
                  r["solve_status"], f"{r['solve_seconds']:.2f}", num(r["participation"], "{:g}"),
                  num(r["recharges"], "{:d}"), f"{r['activities']}/{r['bingo']}",
                  f"{r['paper_seconds']:g}", f"{r['paper_activities']}/{r['paper_bingo']}/"
                  f"{r['paper_recharges']}")
    console.print(t)
    names = list(dict.fromkeys(n for r in report["results"] for n in r["strategies"]))
    s = Table(title="participation / recharges, one muster sim run",
              caption="*: a mandatory task left undone")
    s.add_column("sc", justify="right")
    s.add_column("solve", justify="right")
    for n in names:
        s.add_column(n, justify="right")
    for r in report["results"]:
        cells = []
        for n in names:
            x = r["strategies"][n]
            cells.append(f"{x['participation']:g}/{x['recharges']}"
                         + ("" if x["achieved"] else " *"))
        s.add_row(str(r["scenario"]), f"{num(r['participation'], '{:g}')}/"
                  f"{num(r['recharges'], '{:d}')}", *cells)
    console.print(s)


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("retirement")
    def retirement_cmd(
        scenarios: str = typer.Option(DEFAULT_SCENARIOS, "--scenarios", help="Comma-separated "
                                      "scenarios of RETIRE Table 1 (1: 3 users, 2 robots; 2: 7 "
                                      "users, 3 robots; 3: 10 users, 3 robots)."),
        seconds: float = typer.Option(DEFAULT_SECONDS, "--seconds", help="Time limit of each "
                                      "scenario's muster solve --objective value (wall "
                                      "seconds)."),
        strategies: str = typer.Option(DEFAULT_STRATEGIES, "--strategies", help="Comma-"
                                       "separated strategy names, one muster sim run each per "
                                       "scenario (not planned: the solver's row is its plan)."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes for the sim runs "
                                 "(the report is the same whatever their number)."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON."),
        plot: Optional[str] = typer.Option(None, "--plot", help="Write the PNG (participation "
                                           "per scenario: the solver's and each strategy's "
                                           "bars) here (default: beside --json with .png)."),
    ) -> None:
        """RETIRE Table 3: per scenario the solver's optimal participation and recharges
        (muster solve --objective value, its time) beside the paper's, and what each
        decentralized strategy earns in muster sim on the same mission.

        Example: muster bench retirement --scenarios 1,2 --seconds 30 --json r.json
        """
        console = Console()
        with user_errors():
            chosen_scenarios = parse_scenarios(scenarios)
            if not seconds > 0:
                raise UsageError(f"--seconds {seconds:g}: expected a positive time limit")
            if jobs < 1:
                raise UsageError(f"--jobs {jobs}: expected at least 1")
            chosen = check_strategies(strategies)
            from .cmd_solve import require_ortools
            require_ortools()
        report = retirement_bench(chosen_scenarios, seconds, chosen, jobs, console)
        print_tables(report, console)
        write_report(report, json_file, plot_path(json_file, plot), console, _draw)


def _draw(report: dict, png: Path) -> Path:
    from .bench_retirement_plot import plot_retirement  # (matplotlib: only when asked)

    return plot_retirement(report, png)

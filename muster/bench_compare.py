"""`muster bench compare`: the allocation strategies side by side, in `muster sim`, on one
mission or on every mission of a suite.

Every strategy runs the same missions with the same seeds; per strategy the report gives the
share of runs achieved, the mean makespan of the achieved ones, the mean deviation from the
optimum where one is known (PSPLIB instances with a table beside their directory, found and
read as `bench quality` finds and reads it; with `--solve-seconds T`, `muster solve`'s makespan
for a TOML mission, `muster.bench_compare_solve`), the mean distance driven and messages sent per
run, and the wall time the strategy's runs took.

PSPLIB instances run as `bench quality` runs them (zero travel, heartbeat statuses off:
`bench_quality.BENCH_CONFIG`), so that `gap_pct` is the deviation `bench quality` reports for
the same seed; TOML missions run with the core's default config, as `muster sim` runs them.

What runs is planned and checked in `muster.bench_compare_plan`; the plot is drawn by
`muster.bench_compare_plot`. `--jobs J` runs them in J worker processes
(`muster.bench_runs`, the pool `bench quality` uses); the report is the same whatever J.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from agent import strategies
from agent.strategy import CoreConfig
from missions.psplib import parse_sm

from .bench_compare_plan import MISSION_RUNS, SUITE_RUNS, Plan, builtin_strategies, make_plan
from .bench_eta import expected_line, quality_minutes
from .bench_output import mean, num, outcome, plot_path, plural, write_report
from .bench_quality import BENCH_CONFIG, Instance, deviation_pct
from .bench_runs import run_all
from .errors import user_errors
from .inputs import load_any
from .planned_schedule import DEFAULT_SOLVE_SECONDS, per_case_options
from .sim.engine import SimOptions, simulate
from .strategy_cli import as_dict
from .timeouts import DEFAULT_SIM_TIMEOUT


def run_one(case: Instance, strategy: str, options: Any, seed: int) -> dict:
    """One `muster sim` run; what the aggregate needs from it, and its deviation."""
    t0 = time.perf_counter()
    config = BENCH_CONFIG if case.path.endswith(".sm") else CoreConfig()
    try:
        r = simulate(load_any(case.path), SimOptions(strategy=strategy, strategy_options=options,
                                                     seed=seed, config=config,
                                                     max_time=DEFAULT_SIM_TIMEOUT))
    except strategies.Unsupported as exc:  # it cannot run this mission: a run not achieved
        return {"instance": case.name, "strategy": strategy, "seed": seed, "achieved": False,
                "makespan": None, "optimum": case.optimum, "deviation_pct": None,
                "path_length": 0.0, "messages_total": 0, "refused": str(exc),
                "wall_seconds": round(time.perf_counter() - t0, 3)}
    dev = deviation_pct(r.makespan, case.optimum) if r.achieved else None
    return {"instance": case.name, "strategy": strategy, "seed": seed, "achieved": r.achieved,
            "makespan": round(r.makespan, 6) if r.achieved else None,
            "optimum": case.optimum, "deviation_pct": None if dev is None else round(dev, 4),
            "path_length": round(sum(r.path_length.values()), 3),
            "messages_total": r.messages_total,
            "wall_seconds": round(time.perf_counter() - t0, 3)}


def run_case(args: tuple[Instance, str, Any, int]) -> dict:
    """`run_one` of one work item (what the worker processes are handed)."""
    return run_one(*args)


def run_plan(plan: Plan, console: Console) -> list[dict]:
    """Every run, case by case and seed by seed, all strategies in a row: stopped half-way,
    what ran still compares the strategies on the same cases. planned follows each mission's
    schedule, solved once before the runs (muster.planned_schedule)."""
    with tempfile.TemporaryDirectory(prefix="muster-compare-") as tmp:
        opts = per_case_options(plan.cases, plan.strategies,
                                plan.solve_seconds or DEFAULT_SOLVE_SECONDS, Path(tmp),
                                lambda line: console.print(line, markup=False,
                                                           highlight=False))
        work = [(c, name, opts[(c.name, name)], s) for c in plan.cases for s in plan.seeds
                for name, _ in plan.strategies]
        return run_all(run_case, work, plan.jobs, console, "compare", _last)


def _last(row: dict) -> str:
    made = outcome(row["makespan"], row)
    return f"{row['instance']} {row['strategy']} seed {row['seed']}: {made}"


def aggregate(strategy: str, options: Any, rows: list[dict]) -> dict:
    """One strategy's result: rates and means over its runs (makespan and gap over the
    achieved ones: an unachieved run has no makespan)."""
    done = [r for r in rows if r["achieved"]]
    gaps = [r["deviation_pct"] for r in done if r["deviation_pct"] is not None]
    return {"strategy": strategy, "runs": len(rows),
            "achieved": round(len(done) / len(rows), 4) if rows else 0.0,
            "makespan": mean([r["makespan"] for r in done]), "gap_pct": mean(gaps),
            "path_length": mean([r["path_length"] for r in rows], 3),
            "messages_total": mean([r["messages_total"] for r in rows], 2),
            "wall_seconds": round(sum(r["wall_seconds"] for r in rows), 3),
            "strategy_options": as_dict(strategy, options)}


def compare(plan: Plan, console: Console) -> dict:
    """Run the plan; the report the table, the JSON and the plot are made of."""
    t0 = time.perf_counter()
    rows = run_plan(plan, console)
    results = [aggregate(name, opts, [r for r in rows if r["strategy"] == name])
               for name, opts in plan.strategies]
    return {**plan.target, "instances": [c.name for c in plan.cases],
            "runs_per_instance": len(plan.seeds), "seed": plan.seeds[0], "jobs": plan.jobs,
            "references": plan.references,
            "wall_seconds": round(time.perf_counter() - t0, 2), "results": results,
            "per_run": rows}


# ------------------------------------------------------------------------------ output
def expected(plan: Plan) -> str:
    """How many runs, and how long the PSPLIB ones will take (muster.bench_eta; the TOML
    missions of the library take well under a second each and are not counted)."""
    n_cases, n_seeds, n_strats = len(plan.cases), len(plan.seeds), len(plan.strategies)
    how = (f"{plural(n_cases * n_seeds * n_strats, 'run')}: "
           f"{plural(n_strats, 'strateg', 'y', 'ies')}"
           f" x {plural(n_seeds, 'seed')} x {plural(n_cases, 'mission')}, "
           + ("serial" if plan.jobs == 1 else f"{plan.jobs} workers"))
    sm = [c for c in plan.cases if c.path.endswith(".sm")]
    if not sm:
        return f"bench compare: {how}"
    activities = len(parse_sm(sm[0].path).jobs) - 2  # (the dummy source and sink)
    return expected_line(quality_minutes(len(sm) * n_seeds * n_strats, activities, plan.jobs),
                         how)


def print_table(report: dict, console: Console) -> None:
    where = report.get("mission") or report.get("suite")
    t = Table(title=f"muster bench compare: {where}",
              caption=f"{plural(report['runs_per_instance'], 'run')} per mission and strategy "
              f"from seed {report['seed']}; makespan and gap: means over the achieved runs")
    for col in ("strategy", "runs", "achieved", "makespan", "gap", "path m", "messages",
                "wall s"):
        t.add_column(col, justify="left" if col == "strategy" else "right")
    for r in report["results"]:
        t.add_row(r["strategy"], str(r["runs"]), f"{r['achieved'] * 100:.0f} %",
                  num(r["makespan"], "{:.2f}"), num(r["gap_pct"], "{:.2f} %"),
                  num(r["path_length"], "{:.1f}"), num(r["messages_total"], "{:.0f}"),
                  f"{r['wall_seconds']:.1f}")
    console.print(t)


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("compare")
    def compare_cmd(
        mission: Optional[str] = typer.Option(None, "--mission", help="One mission (.toml) or "
                                              "PSPLIB instance (.sm)."),
        suite: Optional[str] = typer.Option(None, "--suite", help="A directory of *.toml and/or "
                                            "*.sm missions, or j30, j60, j120 (data/psplib)."),
        strategies: Optional[str] = typer.Option(None, "--strategies", help="Comma-separated "
                                                 "strategy names (default: every built-in one: "
                                                 f"{', '.join(builtin_strategies())})."),
        runs: Optional[int] = typer.Option(None, "--runs", help=f"Seeds per mission and "
                                           f"strategy: S, S+1, ... (default {MISSION_RUNS} "
                                           f"with --mission, {SUITE_RUNS} with --suite)."),
        seed: int = typer.Option(0, "--seed", help="The first seed."),
        limit: Optional[int] = typer.Option(None, "--limit", help="Only the first N missions "
                                            "of the suite (natural order)."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes (the report is "
                                 "the same whatever their number)."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON."),
        plot: Optional[str] = typer.Option(None, "--plot", help="Write the PNG plot here "
                                           "(default: beside --json, FILE with .png; without "
                                           "either, no plot)."),
        strategy_opts: Optional[str] = typer.Option(None, "--strategy-opts", help="TOML file "
                                                    "with a table per strategy (\\[dptss] "
                                                    "initial_passes = 100); defaults "
                                                    "otherwise."),
        solve_seconds: float = typer.Option(0.0, "--solve-seconds", help="Solve each TOML "
                                            "mission once with muster solve (CP-SAT, this "
                                            "time limit) and measure gap_pct against its "
                                            "makespan; 0 (default): off. PSPLIB instances "
                                            "keep their published optimum. planned's "
                                            "schedules are solved with this limit too "
                                            f"(0: {DEFAULT_SOLVE_SECONDS:g} s)."),
    ) -> None:
        """Run several strategies on the same missions and seeds in muster sim and compare
        achieved rate, makespan, gap to the optimum, distance, messages and wall time.

        Example: muster bench compare --mission missions/warehouse.toml --json c.json
        """
        console = Console(stderr=False)
        with user_errors():
            plan = make_plan(mission, suite, strategies, runs, seed, limit, jobs,
                             strategy_opts, solve_seconds)
            console.print(expected(plan), markup=False, highlight=False, soft_wrap=True)
            report = compare(plan, console)
        print_table(report, console)
        write_report(report, json_file, plot_path(json_file, plot), console, _draw)


def _draw(report: dict, png: Path) -> Path:
    from .bench_compare_plot import plot_compare  # (matplotlib: only when a plot is asked)

    return plot_compare(report, png)

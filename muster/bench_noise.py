"""`muster bench noise` (issue 15): what a fixed central plan costs when reality departs from
the estimates, beside the decentralized strategies, in `muster sim`.

At noise x every task's work lasts nominal x U(1-x, 1+x) and every robot drives at its speed
x U(1-x, 1+x) (drawn from the run's seed, unknown to the robots: `SimOptions.duration_noise`,
`travel_noise`). `planned` follows one `muster solve` schedule per mission, solved once on the
estimates before any run (muster.planned_schedule); the others decide as they go. Per
(strategy, noise): runs, achieved rate, makespan mean and sample stdev over the achieved runs;
after the table a sentence computed from the results says whether the decentralized
strategies beat `planned` as noise grows (the point of an incremental scheme).

The missions and strategies are parsed as `bench compare` parses them
(muster.bench_compare_plan), the runs go through `bench_runs.run_all` (`--jobs`).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from .bench_compare_plan import mission_cases, parse_strategies, resolve_all, suite_cases
from .bench_output import num, outcome, plot_path, plural, spread, write_report
from .bench_runs import run_all
from .errors import UsageError, user_errors
from .inputs import load_any
from .planned_schedule import DEFAULT_SOLVE_SECONDS, per_case_options
from .sim.engine import SimOptions, simulate
from .timeouts import DEFAULT_SIM_TIMEOUT

DEFAULT_NOISE = "0,0.1,0.3,0.5"
DEFAULT_STRATEGIES = "dptss,greedy,planned"
DEFAULT_RUNS = 5


def parse_noise(text: str) -> list[float]:
    """`--noise 0.1,0.3`: fractions in [0, 1), each once, in the order given."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--noise {text!r}: expected fractions like 0.1,0.3,0.5") from None
    if not values:
        raise UsageError(f"--noise {text!r}: expected fractions like 0.1,0.3,0.5")
    for v in values:
        if not 0.0 <= v < 1.0:
            raise UsageError(f"--noise {text!r}: {v:g} is not in [0, 1)")
    if len(set(values)) != len(values):
        raise UsageError(f"--noise {text!r}: a level is given twice")
    return values


def run_one(item: tuple[str, str, str, Any, float, int]) -> dict:
    """One run: (mission name, path, strategy, options, noise, seed) -> its row."""
    name, path, strategy, options, noise, seed = item
    r = simulate(load_any(path), SimOptions(strategy=strategy, strategy_options=options,
                                            seed=seed, duration_noise=noise,
                                            travel_noise=noise, max_time=DEFAULT_SIM_TIMEOUT))
    return {"mission": name, "strategy": strategy, "noise": noise, "seed": seed,
            "achieved": r.achieved, "makespan": round(r.makespan, 6) if r.achieved else None,
            "reason": r.reason, "wall_seconds": round(r.wall_seconds, 3)}


def _last(row: dict) -> str:
    made = outcome(row["makespan"], row)
    return f"{row['mission']} {row['strategy']} noise {row['noise']:g} seed {row['seed']}: {made}"


def aggregate(rows: list[dict], strategy: str, noise: float) -> dict:
    mine = [r for r in rows if r["strategy"] == strategy and r["noise"] == noise]
    spans = [r["makespan"] for r in mine if r["achieved"]]
    return {"strategy": strategy, "noise": noise, "runs": len(mine),
            "achieved": round(len(spans) / len(mine), 4) if mine else 0.0,
            "makespan": spread(spans)}


def verdict(results: list[dict]) -> str:
    """Whether each decentralized strategy beats planned at the highest noise, and how its
    margin moved from the lowest: computed from the results, never assumed."""
    by = {(r["strategy"], r["noise"]): r["makespan"]["mean"] for r in results}
    levels = sorted({r["noise"] for r in results})
    others = list(dict.fromkeys(r["strategy"] for r in results if r["strategy"] != "planned"))
    if "planned" not in {r["strategy"] for r in results} or not others:
        return "no comparison with planned (it must run beside another strategy)"
    lo, hi = levels[0], levels[-1]
    said = []
    for s in others:
        a, b = (by.get((s, x)) for x in (lo, hi))
        pa, pb = (by.get(("planned", x)) for x in (lo, hi))
        if None in (a, b, pa, pb):
            said.append(f"{s}: not comparable (a level without achieved runs)")
            continue
        da, db = (a - pa) / pa * 100, (b - pb) / pb * 100
        win = "beats" if db < 0 else "does not beat"
        trend = "gains on" if db < da else "loses ground to"
        said.append(f"{s} {win} planned at noise {hi:g} ({b:.2f} vs {pb:.2f} s, {db:+.1f} %; "
                    f"{da:+.1f} % at {lo:g}: it {trend} planned as noise grows)")
    return "; ".join(said)


def noise_bench(cases: list, strategies: list[tuple[str, Any]], levels: list[float],
                runs: int, seed: int, jobs: int, solve_seconds: float,
                schedules_dir: Path, console: Console) -> dict:
    t0 = time.perf_counter()
    opts = per_case_options(cases, strategies, solve_seconds, schedules_dir,
                            lambda line: console.print(line, markup=False, highlight=False))
    work = [(c.name, c.path, name, opts[(c.name, name)], x, seed + k)
            for c in cases for x in levels for k in range(runs) for name, _ in strategies]
    rows = run_all(run_one, work, jobs, console, "noise", _last)
    results = [aggregate(rows, name, x) for name, _ in strategies for x in levels]
    return {"missions": [c.path for c in cases], "noise": levels, "runs": runs, "seed": seed,
            "jobs": jobs, "solve_seconds": solve_seconds,
            "schedules": {c.name: getattr(opts[(c.name, "planned")], "schedule", None)
                          for c in cases if (c.name, "planned") in opts},
            "results": results, "verdict": verdict(results),
            "wall_seconds": round(time.perf_counter() - t0, 2), "per_run": rows}


def print_table(report: dict, console: Console) -> None:
    t = Table(title="muster bench noise: " + ", ".join(Path(m).name for m in report["missions"]),
              caption=f"{plural(report['runs'], 'run')} per mission, strategy and noise from "
              f"seed {report['seed']}; durations and speeds x U(1-noise, 1+noise)")
    for col in ("strategy", "noise", "runs", "achieved", "makespan", "stdev"):
        t.add_column(col, justify="left" if col == "strategy" else "right")
    for r in report["results"]:
        t.add_row(r["strategy"], f"{r['noise']:g}", str(r["runs"]), f"{r['achieved'] * 100:.0f} %",
                  num(r["makespan"]["mean"], "{:.2f}"), num(r["makespan"]["stdev"], "{:.2f}"))
    console.print(t)
    console.print(report["verdict"], markup=False, highlight=False, soft_wrap=True)


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("noise")
    def noise_cmd(
        mission: Optional[str] = typer.Option(None, "--mission", help="One mission (.toml)."),
        suite: Optional[str] = typer.Option(None, "--suite", help="A directory of *.toml "
                                            "missions (every one runs)."),
        noise: str = typer.Option(DEFAULT_NOISE, "--noise", help="Comma-separated noise "
                                  "levels x in [0, 1): actual durations and speeds = "
                                  "estimates x U(1-x, 1+x)."),
        runs: int = typer.Option(DEFAULT_RUNS, "--runs", help="Seeds per mission, strategy "
                                 "and level: S, S+1, ..."),
        seed: int = typer.Option(0, "--seed", help="The first seed."),
        strategies: str = typer.Option(DEFAULT_STRATEGIES, "--strategies", help="Comma-"
                                       "separated strategy names; planned follows muster "
                                       "solve's schedule of each mission."),
        solve_seconds: float = typer.Option(DEFAULT_SOLVE_SECONDS, "--solve-seconds",
                                            help="Time limit of the one muster solve per "
                                            "mission that planned follows (wall seconds)."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes (the report is "
                                 "the same whatever their number)."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON "
                                                "(the schedules are written beside it)."),
        plot: Optional[str] = typer.Option(None, "--plot", help="Write the PNG (makespan "
                                           "against noise, a line per strategy) here "
                                           "(default: beside --json with .png)."),
    ) -> None:
        """Makespan of each strategy and of planned (muster solve's schedule, fixed) as actual
        durations and travel deviate from the estimates, and whether the decentralized
        strategies beat the plan as noise grows.

        Example: muster bench noise --mission missions/heavy-boxes.toml --json n.json
        """
        console = Console()
        with user_errors():
            if (mission is None) == (suite is None):
                raise UsageError("give one of --mission FILE or --suite DIR")
            if runs < 1:
                raise UsageError(f"--runs {runs}: expected at least 1")
            if jobs < 1:
                raise UsageError(f"--jobs {jobs}: expected at least 1")
            if not solve_seconds > 0:
                raise UsageError(f"--solve-seconds {solve_seconds:g}: expected a positive "
                                 "time limit")
            levels = parse_noise(noise)
            chosen = resolve_all(parse_strategies(strategies), None)
            cases = mission_cases(mission) if mission else suite_cases(str(suite), None)[1]
            console.print(f"bench noise: {plural(len(cases) * len(levels) * runs * len(chosen), 'run')}",
                          markup=False, highlight=False)
            with tempfile.TemporaryDirectory(prefix="muster-noise-") as tmp:
                where = Path(json_file).parent if json_file else Path(tmp)
                report = noise_bench(cases, chosen, levels, runs, seed, jobs, solve_seconds,
                                     where, console)
        print_table(report, console)
        write_report(report, json_file, plot_path(json_file, plot), console, _draw)


def _draw(report: dict, png: Path) -> Path:
    from .bench_noise_plot import plot_noise  # (matplotlib: only when a plot is asked)

    return plot_noise(report, png)

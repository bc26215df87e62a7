"""`muster bench team-size`: DPTSS (DEMIR-CF) Fig. 1, the scalability experiment, in `muster sim`.

The pick-up/delivery mission (missions/warehouse.toml: 20 items at fixed places, each carried
to the centre) runs with teams of growing size; per team size and seed the mission's fleet is
resized as `--robots N` resizes it (its robot types in proportion) and every robot starts at a
random place drawn from the seed (`missions.fleet.with_random_starts`: "the robot locations are
randomly determined"), the items staying where the mission puts them ("fixed locations for each
run"); the sim's seed is the same seed. Per (strategy, team size) the report gives the share of
runs achieved, the completion time (makespan) and the team's total path length, mean and
standard deviation over the achieved runs, messages per run and wall time, then says whether
the paper's trend holds: completion time falls as the team grows, path length varies little.

What runs is planned and checked in `muster.bench_team_size_plan`; the plot (Fig. 1's two
panels) is drawn by `muster.bench_team_size_plot`. `--jobs J` runs the runs in J worker
processes (`muster.bench_runs`); the report is the same whatever J.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from agent import strategies
from missions.fleet import with_random_starts
from missions.model import Mission

from .bench_output import num, outcome, plot_path, plural, spread, write_report
from .bench_runs import run_all
from .bench_team_size_plan import DEFAULT_MISSION, DEFAULT_ROBOTS, DEFAULT_SEEDS, Plan, \
    make_plan
from .errors import user_errors
from .sim.engine import SimOptions, simulate
from .strategy_cli import as_dict
from .timeouts import DEFAULT_SIM_TIMEOUT

PATH_SPREAD_LITTLE = 0.25  # path length "varies little": (max - min) / mean across team sizes


def run_one(mission: Mission, strategy: str, options: Any, robots: int, seed: int) -> dict:
    """One run: `robots` robots at the random starts of `seed`, the sim seeded with it too."""
    t0 = time.perf_counter()
    m = with_random_starts(mission, robots, seed)
    row = {"strategy": strategy, "robots": robots, "seed": seed,
           "starts": [list(r.pose[:2]) for r in m.robots]}
    try:
        r = simulate(m, SimOptions(strategy=strategy, strategy_options=options, seed=seed,
                                   max_time=DEFAULT_SIM_TIMEOUT))
    except strategies.Unsupported as exc:  # it cannot run this mission: a run not achieved
        return {**row, "achieved": False, "completion_time": None, "path_length": None,
                "messages_total": 0, "refused": str(exc),
                "wall_seconds": round(time.perf_counter() - t0, 3)}
    return {**row, "achieved": r.achieved,
            "completion_time": round(r.makespan, 6) if r.achieved else None,
            "path_length": round(sum(r.path_length.values()), 3),
            "messages_total": r.messages_total,
            "wall_seconds": round(time.perf_counter() - t0, 3)}


def run_case(args: tuple[Mission, str, Any, int, int]) -> dict:
    """`run_one` of one work item (what the worker processes are handed)."""
    return run_one(*args)


def run_plan(plan: Plan, console: Console) -> list[dict]:
    """Every run, size by size and seed by seed, all strategies in a row: stopped half-way,
    what ran still compares the strategies on the same teams."""
    work = [(plan.mission, name, opts, n, s) for n in plan.sizes for s in plan.seeds
            for name, opts in plan.strategies]
    return run_all(run_case, work, plan.jobs, console, "team-size", _last)


def _last(row: dict) -> str:
    made = outcome(row["completion_time"], row)
    return f"{row['strategy']} {plural(row['robots'], 'robot')} seed {row['seed']}: {made}"


def aggregate(strategy: str, robots: int, rows: list[dict]) -> dict:
    """One (strategy, team size) result. Completion time and path length over the achieved
    runs only: an unachieved run has no completion time, and its path stops at the timeout."""
    done = [r for r in rows if r["achieved"]]
    return {"strategy": strategy, "robots": robots, "runs": len(rows),
            "achieved": round(len(done) / len(rows), 4) if rows else 0.0,
            "completion_time": spread([r["completion_time"] for r in done]),
            "path_length": spread([r["path_length"] for r in done]),
            "messages_total": round(statistics.fmean(r["messages_total"] for r in rows), 2)
            if rows else None,
            "wall_seconds": round(sum(r["wall_seconds"] for r in rows), 3)}


def trend(results: list[dict]) -> dict[str, dict]:
    """Per strategy, whether the paper's trend holds in these results: completion time at the
    largest team below that at the smallest, and the path length's spread across team sizes
    ((max - min) / mean of the per-size means) at most PATH_SPREAD_LITTLE."""
    out = {}
    for name in dict.fromkeys(r["strategy"] for r in results):
        mine = sorted((r for r in results if r["strategy"] == name
                       and r["completion_time"]["mean"] is not None), key=lambda r: r["robots"])
        if len({r["robots"] for r in mine}) < 2:
            out[name] = {"holds": None, "why": "fewer than two team sizes achieved"}
            continue
        first, last = mine[0], mine[-1]
        paths = [r["path_length"]["mean"] for r in mine]
        rel = (max(paths) - min(paths)) / statistics.fmean(paths) if any(paths) else 0.0
        falls = last["completion_time"]["mean"] < first["completion_time"]["mean"]
        out[name] = {"holds": falls and rel <= PATH_SPREAD_LITTLE, "time_falls": falls,
                     "path_spread": round(rel, 4),
                     "why": f"completion time {first['completion_time']['mean']:.1f} s at "
                            f"{plural(first['robots'], 'robot')} -> {last['completion_time']['mean']:.1f}"
                            f" s at {last['robots']} ({'falls' if falls else 'does not fall'}),"
                            f" path length spread {rel * 100:.0f} % of its mean "
                            f"({'<=' if rel <= PATH_SPREAD_LITTLE else '>'} "
                            f"{PATH_SPREAD_LITTLE * 100:.0f} %)"}
    return out


def trend_line(verdicts: dict[str, dict]) -> str:
    """The one line said after the table."""
    said = {True: "holds", False: "does not hold", None: "cannot say"}
    parts = [f"{name} {said[v['holds']]} ({v['why']})" for name, v in verdicts.items()]
    return ("paper's trend (DPTSS Fig. 1: completion time falls as the team grows, total path "
            "length varies little): " + "; ".join(parts))


def team_size(plan: Plan, console: Console) -> dict:
    """Run the plan; the report the table, the JSON and the plot are made of."""
    t0 = time.perf_counter()
    rows = run_plan(plan, console)
    results = [aggregate(name, n, [r for r in rows if r["strategy"] == name
                                   and r["robots"] == n])
               for name, _ in plan.strategies for n in plan.sizes]
    return {"mission": plan.path, "robots": plan.sizes, "seeds": len(plan.seeds),
            "seed": plan.seeds[0], "jobs": plan.jobs,
            "strategy_options": {name: as_dict(name, o) for name, o in plan.strategies},
            "wall_seconds": round(time.perf_counter() - t0, 2), "results": results,
            "trend": trend(results), "per_run": rows}


# ------------------------------------------------------------------------------ output
def expected(plan: Plan) -> str:
    """How many runs (muster.bench_eta estimates the wall time from the mission's size)."""
    from .bench_eta import expected_line, team_size_minutes

    n_runs = len(plan.sizes) * len(plan.seeds) * len(plan.strategies)
    how = (f"{plural(n_runs, 'run')}: {plural(len(plan.strategies), 'strateg', 'y', 'ies')} x "
           f"{plural(len(plan.sizes), 'team size')} x {plural(len(plan.seeds), 'seed')}, "
           + ("serial" if plan.jobs == 1 else f"{plan.jobs} workers"))
    minutes = team_size_minutes(plan.sizes, len(plan.seeds) * len(plan.strategies),
                                len(plan.mission.tasks), plan.jobs)
    return expected_line(minutes, how)


def print_table(report: dict, console: Console) -> None:
    t = Table(title=f"muster bench team-size: {report['mission']}", 
              caption=f"{plural(report['seeds'], 'run')} per size (seeds from {report['seed']}), "
              "random starts; time (completion), path: mean, sd over achieved runs")
    # (mean and sd apart, the runs in the caption: the table fits 80 columns, a log's width)
    for col in ("strategy", "robots", "achieved", "time s", "sd", "path m", "sd",
                "msgs", "wall s"):
        t.add_column(col, justify="left" if col == "strategy" else "right")
    for r in report["results"]:
        t.add_row(r["strategy"], str(r["robots"]),
                  f"{r['achieved'] * 100:.0f} %", *_pm(r["completion_time"]),
                  *_pm(r["path_length"]), num(r["messages_total"], "{:.0f}"),
                  f"{r['wall_seconds']:.1f}")
    console.print(t)


def _pm(s: dict) -> tuple[str, str]:
    return num(s["mean"], "{:.1f}"), num(s["stdev"], "{:.1f}")


def _draw(report: dict, png: Path) -> Path:
    from .bench_team_size_plot import plot_team_size  # (matplotlib: only when a plot is asked)

    return plot_team_size(report, png)


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("team-size")
    def team_size_cmd(
        mission: str = typer.Option(DEFAULT_MISSION, "--mission", help="The mission (.toml): "
                                    "its tasks and items as they are, its fleet resized to "
                                    "each team size (robot types in proportion)."),
        robots: str = typer.Option(DEFAULT_ROBOTS, "--robots", help="Comma-separated team "
                                   "sizes, each at least 1."),
        seeds: int = typer.Option(DEFAULT_SEEDS, "--seeds", help="Runs per team size and "
                                  "strategy: seeds S, S+1, ...; each draws the robots' random "
                                  "starts and seeds the sim."),
        seed: int = typer.Option(0, "--seed", help="The first seed (S)."),
        strategies_: str = typer.Option("dptss", "--strategies", help="Comma-separated "
                                        "strategy names (one line and error bars each)."),
        strategy_opts: Optional[str] = typer.Option(None, "--strategy-opts", help="TOML file "
                                                    "with a table per strategy (\\[dptss] "
                                                    "initial_passes = 100); defaults "
                                                    "otherwise."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes (the report is "
                                 "the same whatever their number)."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON."),
        plot: Optional[str] = typer.Option(None, "--plot", help="Write the PNG plot here "
                                           "(default: beside --json, FILE with .png; without "
                                           "either, no plot)."),
    ) -> None:
        """DPTSS Fig. 1 (scalability): the pick-up/delivery mission with teams of growing
        size at random starts, items fixed; completion time and total path length per team
        size, and whether completion time falls while path length varies little.

        Example: muster bench team-size --robots 2,4,8 --seeds 3 --json t.json
        """
        console = Console(stderr=False)
        with user_errors():
            plan = make_plan(mission, robots, seeds, seed, strategies_, strategy_opts, jobs)
            console.print(expected(plan), markup=False, highlight=False, soft_wrap=True)
            report = team_size(plan, console)
        print_table(report, console)
        console.print(trend_line(report["trend"]), markup=False, highlight=False,
                      soft_wrap=True)
        write_report(report, json_file, plot_path(json_file, plot), console, _draw)

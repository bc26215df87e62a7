"""`muster bench survey`: SURVEY §3's experiment and its Fig. 12, in `muster sim`.

50 identical robots of three capability groups converge on a task divided into 5 subtasks
(`missions.generate.survey_mission`); each strategy runs K missions, seeds S..S+K-1 (each a new
mission and sim seed). Per robot it measures the distance driven and the convergence time (its
coalition's start at its subtask, `muster.bench_survey_metrics`); per strategy the report gives
the share of runs achieved, the means of both over all robots, the makespan, the wall time, and
Fig. 12's 10 chosen robots R1..R10 (nearest to farthest start) with the mean over runs of
their distance and convergence time. The table prints both; `--json` writes them; the plot
(`muster.bench_survey_plot`) draws Fig. 12's bars, one panel per strategy.

What runs is checked first (`muster.bench_survey_plan`, exit 2 naming the flag); `--jobs J`
runs the runs in J worker processes (`muster.bench_runs`); the report is the same whatever J.
"""

from __future__ import annotations

import time
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

from agent import strategies
from missions.generate import survey_mission

from .bench_output import mean, num, plot_path, plural, write_report
from .bench_runs import run_all
from .bench_survey_metrics import chosen_robots, convergence_times, start_distances
from .bench_survey_plan import DEFAULT_STRATEGIES, RUNS, SurveyPlan, expected, make_plan
from .errors import user_errors
from .sim.engine import SimOptions, simulate
from .strategy_cli import as_dict
from .timeouts import DEFAULT_SIM_TIMEOUT


def run_one(strategy: str, options: Any, seed: int, robots: int, subtasks: int) -> dict:
    """One run: the survey mission of `seed` in muster sim with the same seed."""
    t0 = time.perf_counter()
    mission = survey_mission(robots, subtasks, seed)
    start = start_distances(mission)
    row = {"strategy": strategy, "seed": seed, "achieved": False, "makespan": None}
    try:
        r = simulate(mission, SimOptions(strategy=strategy, strategy_options=options, seed=seed,
                                         max_time=DEFAULT_SIM_TIMEOUT))
    except strategies.Unsupported as exc:  # it cannot run this mission: a run not achieved
        driven, conv = {rid: 0.0 for rid in start}, {}
        row["refused"] = str(exc)
    else:
        driven, conv = r.path_length, convergence_times(r.tasks)
        row.update(achieved=r.achieved, makespan=round(r.makespan, 6) if r.achieved else None)
    row.update(
        distance_m=mean([driven.get(rid, 0.0) for rid in start], 3),
        convergence_s=mean(list(conv.values()), 3), converged=len(conv),
        ranked=[{"rank": k + 1, "robot": rid, "start_m": start[rid],
                 "distance_m": round(driven.get(rid, 0.0), 3), "convergence_s": _round(conv.get(rid))}
                for k, rid in enumerate(chosen_robots(start))],
        wall_seconds=round(time.perf_counter() - t0, 3))
    return row


def run_case(args: tuple[str, Any, int, int, int]) -> dict:
    """`run_one` of one work item (what the worker processes are handed)."""
    return run_one(*args)


def _last(row: dict) -> str:
    made = "not achieved" if row["makespan"] is None else f"{row['makespan']:g}"
    return f"{row['strategy']} seed {row['seed']}: {row.get('refused', made)}"


def aggregate(strategy: str, options: Any, rows: list[dict]) -> dict:
    """One strategy's result: rates and means over its runs; a mean of convergence times is
    over the robots that converged (one that never did has no time), makespan over the
    achieved runs."""
    done = [r for r in rows if r["achieved"]]
    ranks = max((len(r["ranked"]) for r in rows), default=0)
    robots = []
    for k in range(ranks):
        at = [r["ranked"][k] for r in rows if len(r["ranked"]) > k]
        robots.append({"rank": k + 1, "start_m": mean([a["start_m"] for a in at], 3),
                       "distance_m": mean([a["distance_m"] for a in at], 3),
                       "convergence_s": mean([a["convergence_s"] for a in at
                                              if a["convergence_s"] is not None], 3)})
    return {"strategy": strategy, "runs": len(rows),
            "achieved": round(len(done) / len(rows), 4) if rows else 0.0,
            "distance_m": mean([r["distance_m"] for r in rows], 3),
            "convergence_s": mean([r["convergence_s"] for r in rows
                                   if r["convergence_s"] is not None], 3),
            "makespan": mean([r["makespan"] for r in done]),
            "wall_seconds": round(sum(r["wall_seconds"] for r in rows), 3),
            "robots": robots, "strategy_options": as_dict(strategy, options)}


def survey(plan: SurveyPlan, console: Console) -> dict:
    """Run the plan, seed by seed with all strategies in a row (stopped half-way, what ran still
    compares them on the same missions); the report the table, JSON and plot are made of."""
    t0 = time.perf_counter()
    work = [(name, opts, s, plan.robots, plan.subtasks) for s in plan.seeds
            for name, opts in plan.strategies]
    rows = run_all(run_case, work, plan.jobs, console, "survey", _last)
    results = [aggregate(name, opts, [r for r in rows if r["strategy"] == name])
               for name, opts in plan.strategies]
    return {"robots": plan.robots, "subtasks": plan.subtasks, "seed": plan.seeds[0],
            "runs": len(plan.seeds), "jobs": plan.jobs,
            "wall_seconds": round(time.perf_counter() - t0, 2), "results": results,
            "per_run": rows}


# ------------------------------------------------------------------------------ output
def print_tables(report: dict, console: Console) -> None:
    """One row per strategy, then Fig. 12's R1..R10 per strategy (distance / convergence)."""
    runs = plural(report["runs"], "run")
    t = Table(title=f"muster bench survey: {report['robots']} robots, "
              f"{report['subtasks']} subtasks", caption=f"{runs} per strategy from seed "
              f"{report['seed']}; means over all robots (convergence: those that converged), "
              "makespan over the achieved runs")
    for col in ("strategy", "runs", "achieved", "distance m", "convergence s", "makespan",
                "wall s"):
        t.add_column(col, justify="left" if col == "strategy" else "right")
    for r in report["results"]:
        t.add_row(r["strategy"], str(r["runs"]), f"{r['achieved'] * 100:.0f} %",
                  num(r["distance_m"], "{:.1f}"), num(r["convergence_s"], "{:.1f}"),
                  num(r["makespan"], "{:.1f}"), f"{r['wall_seconds']:.1f}")
    console.print(t)
    # Ranks down, strategies across: five strategies fit 80 columns unwrapped, ten ranks would not.
    results = report["results"]
    fig = Table(title="Fig. 12: the chosen robots, nearest start (R1) to farthest",
                caption="distance m/convergence s, means over the runs; start: to the "
                "nearest subtask")
    for col in ("robot", "start m", *(r["strategy"] for r in results)):
        fig.add_column(col, justify="left" if col == "robot" else "right", no_wrap=True)
    ranks = max((len(r["robots"]) for r in results), default=0)
    for k in range(ranks):
        at = [r["robots"][k] for r in results]
        fig.add_row(f"R{k + 1}", num(at[0]["start_m"], "{:.1f}"),
                    *(f"{num(a['distance_m'], '{:.1f}')}/{num(a['convergence_s'], '{:.1f}')}"
                      for a in at))
    console.print(fig)


def _draw(report: dict, png: Any) -> Any:
    from .bench_survey_plot import plot_survey  # (matplotlib: only when a plot is asked)

    return plot_survey(report, png)


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("survey")
    def survey_cmd(
        robots: int = typer.Option(50, "--robots", help="Robots of the survey mission (the "
                                   "survey's 50), split at random into the high, medium and "
                                   "low capability groups."),
        subtasks: int = typer.Option(5, "--subtasks", help="Subtasks of the task T (the "
                                     "survey's 5), each needing robots / subtasks robots; at "
                                     "most --robots."),
        runs: int = typer.Option(RUNS, "--runs", help="Runs per strategy, seeds S..S+K-1, each "
                                 "a new mission and sim seed."),
        seed: int = typer.Option(0, "--seed", help="The first seed S."),
        strategies: Optional[str] = typer.Option(None, "--strategies", help="Comma-separated "
                                                 "strategy names (default: "
                                                 f"{DEFAULT_STRATEGIES}; each must be "
                                                 "registered)."),
        strategy_opts: Optional[str] = typer.Option(None, "--strategy-opts", help="TOML file "
                                                    "with a table per strategy (\\[dptss] "
                                                    "initial_passes = 100; docs/core.md lists "
                                                    "each strategy's options); defaults "
                                                    "otherwise."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Worker processes (the report is "
                                 "the same whatever their number)."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON."),
        plot: Optional[str] = typer.Option(None, "--plot", help="Write Fig. 12's PNG here "
                                           "(default: beside --json, FILE with .png; without "
                                           "either, no plot)."),
    ) -> None:
        """Reproduce the survey's §3 experiment (SURVEY in docs/references.md) and its Fig. 12:
        robots of three capability groups converge on a task divided into subtasks; per
        strategy, achieved rate, mean distance driven and convergence time (the robot's
        coalition starting at its subtask), makespan, and the 10 robots R1..R10 from the
        nearest start to the farthest.

        Example: muster bench survey --strategies alliance,market,dptss --json s.json
        """
        console = Console(stderr=False)
        with user_errors():
            plan = make_plan(robots, subtasks, runs, seed, strategies, strategy_opts, jobs)
            console.print(expected(plan), markup=False, highlight=False, soft_wrap=True)
            report = survey(plan, console)
        print_tables(report, console)
        write_report(report, json_file, plot_path(json_file, plot), console, _draw)


def _round(v: float | None) -> float | None:
    return None if v is None else round(v, 3)

"""`muster bench quality`: decentralized schedules against PSPLIB's optimal makespans.

Every `.sm` instance of a suite is imported as a zero-travel mission and run in `muster sim`
with one decision core per robot; its makespan is compared with the published optimum (or best
known). Heartbeat statuses are off here: in a zero-travel mission they carry nothing the
allocation uses, and the benchmark measures allocation quality, not heartbeat traffic.
"""

from __future__ import annotations

import json
import os
import re
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from agent.strategy import CoreConfig
from missions.errors import MissionError, Problem
from missions.psplib import SUITES, load_optimum_table, parse_sm, suite_dir, to_mission

from .bench_eta import expected_line, quality_minutes
from .bench_runs import run_all
from .errors import UsageError, user_errors
from .planned_schedule import DEFAULT_SOLVE_SECONDS, per_case_options
from .strategy_cli import opt_option, opts_file_option, record, strategy_option
from .strategy_cli import resolve as resolve_strategy
from .sim.engine import SimOptions, simulate

BENCH_CONFIG = CoreConfig(status_period=0.0, status_on_change=False)


@dataclass(frozen=True)
class Instance:
    name: str
    path: str
    optimum: float | None


def natural_key(name: str) -> list:
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name)]


def find_optimum_table(suite: Path) -> Path | None:
    """`<suite>opt.sm`, else `<suite>hrs.sm`, next to the suite directory (PSPLIB layout)."""
    for suffix in ("opt.sm", "hrs.sm"):
        p = suite.parent / f"{suite.name}{suffix}"
        if p.exists():
            return p
    return None


def instances(suite: Path, table: Path | None, limit: int | None) -> list[Instance]:
    if not suite.is_dir():
        raise UsageError(f"--suite {suite}: not a directory of PSPLIB .sm files")
    files = sorted(suite.glob("*.sm"), key=lambda p: natural_key(p.stem))
    if not files:
        raise UsageError(f"--suite {suite}: no .sm files in it")
    opt = load_optimum_table(table) if table else {}
    out = [Instance(f.stem, str(f), opt.get(f.stem)) for f in files]
    if table and not any(i.optimum is not None for i in out):
        raise MissionError([Problem(str(table), "instances",
                                    f"no row matches an instance of {suite} "
                                    f"(e.g. {files[0].stem})")])
    return out[:limit] if limit else out


def deviation_pct(makespan: float, optimum: float | None) -> float | None:
    """How far `makespan` is above the optimum, in % of it (None: no optimum known). Shared
    with `bench compare`, so that both report the same figure for the same run."""
    if not optimum:
        return None
    return (makespan - optimum) / optimum * 100.0


def run_one(args: tuple[Instance, str, object, int]) -> dict:
    inst, strategy, options, seed = args
    t0 = time.perf_counter()
    mission = to_mission(parse_sm(inst.path))
    r = simulate(mission, SimOptions(strategy=strategy, strategy_options=options, seed=seed,
                                     config=BENCH_CONFIG, max_time=1e5))
    dev = deviation_pct(r.makespan, inst.optimum) if r.achieved else None
    return {"instance": inst.name, "makespan": round(r.makespan, 6), "optimum": inst.optimum,
            "deviation_pct": None if dev is None else round(dev, 4), "achieved": r.achieved,
            "robots": r.robots, "messages_total": r.messages_total, "decisions": r.decisions,
            "wall_seconds": round(time.perf_counter() - t0, 3)}


def run_suite(suite: Path, table: Path | None, strategy: str, limit: int | None, jobs: int,
              seed: int, console: Console, options: object = None) -> dict:
    insts = instances(suite, table, limit)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="muster-quality-") as tmp:
        # planned follows each instance's muster solve schedule, solved once before its run
        opts = per_case_options(insts, [(strategy, options)], DEFAULT_SOLVE_SECONDS,
                                Path(tmp), lambda line: console.print(line, markup=False,
                                                                      highlight=False))
        work = [(i, strategy, opts[(i.name, strategy)], seed) for i in insts]
        results = run_all(run_one, work, jobs, console, f"{suite.name} {strategy}", _last)
    wall = time.perf_counter() - t0
    devs = [r["deviation_pct"] for r in results if r["deviation_pct"] is not None]
    return {
        "suite": str(suite), **record(strategy, options), "instances": len(results),
        "mean_deviation_pct": round(statistics.fmean(devs), 4) if devs else None,
        "max_deviation_pct": round(max(devs), 4) if devs else None,
        "optimal_hits": sum(1 for d in devs if d <= 1e-9),
        "failed": sum(1 for r in results if not r["achieved"]),
        "wall_seconds": round(wall, 2), "jobs": jobs, "seed": seed,
        "optimum_table": str(table) if table else None, "results": results,
    }


def _expected(insts: list[Instance], jobs: int) -> str:
    """The line that says how long the suite will take (muster.bench_eta)."""
    activities = len(parse_sm(insts[0].path).jobs) - 2  # (the dummy source and sink)
    workers = max(1, min(jobs, os.cpu_count() or 1))
    return expected_line(quality_minutes(len(insts), activities, jobs),
                         f"{len(insts)} instance{'s' if len(insts) > 1 else ''} of "
                         f"{activities} activities on {workers} "
                         f"worker{'s' if workers > 1 else ''}; j30 took 21 min with --jobs 2 "
                         "on 2 cores")


def _last(res: dict) -> str:
    d = res["deviation_pct"]
    return f"{res['instance']} {res['makespan']:g}" + ("" if d is None else f" ({d:+.1f}%)")


def print_table(report: dict, console: Console) -> None:
    t = Table(title=f"muster bench quality: {report['suite']} ({report['strategy']})")
    t.add_column("measure")
    t.add_column("value", justify="right")
    rows = [("instances", report["instances"]),
            ("achieved", report["instances"] - report["failed"]),
            ("failed", report["failed"]),
            ("mean deviation from optimum", _pct(report["mean_deviation_pct"])),
            ("max deviation from optimum", _pct(report["max_deviation_pct"])),
            ("optimal hits", report["optimal_hits"]),
            ("wall seconds", report["wall_seconds"]),
            ("jobs", report["jobs"])]
    for k, v in rows:
        t.add_row(k, str(v))
    console.print(t)


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f} %"


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("quality")
    def quality(
        suite: str = typer.Option(..., "--suite", help="A suite kept in the repository by "
                                  f"name ({', '.join(SUITES)}: data/psplib), or a directory of "
                                  "PSPLIB .sm instances."),
        opt: Optional[str] = typer.Option(None, "--opt", help="Optimum table: j30opt.sm, "
                                          "jXXhrs.sm or 'instance makespan' lines (default: "
                                          "<suite>opt.sm or <suite>hrs.sm beside the suite)."),
        strategy: str = strategy_option(),
        strategy_opt: list[str] = opt_option(),
        strategy_opts: Optional[str] = opts_file_option(),
        limit: Optional[int] = typer.Option(None, "--limit", help="Only the first N instances."),
        jobs: int = typer.Option(1, "--jobs", "-j", help="Parallel worker processes."),
        seed: int = typer.Option(0, "--seed"),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the report JSON."),
    ) -> None:
        """Run every PSPLIB instance of a suite in muster sim (zero travel) and compare the
        makespans with the optimum.

        Example: muster bench quality --suite j30 --jobs 2 --json q.json
        """
        console = Console(stderr=False)
        with user_errors():
            strategy, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
            if jobs < 1:
                raise UsageError(f"--jobs {jobs}: expected at least 1")
            if limit is not None and limit < 1:
                raise UsageError(f"--limit {limit}: expected at least 1")
            try:
                suite_p = suite_dir(suite)
            except FileNotFoundError as exc:
                raise UsageError(f"--suite {exc}") from None
            table = Path(opt) if opt else find_optimum_table(suite_p)
            if table is not None and not table.exists():
                raise UsageError(f"--opt {table}: no such file")
            console.print(_expected(instances(suite_p, table, limit), jobs), markup=False,
                          highlight=False, soft_wrap=True)
            report = run_suite(suite_p, table, strategy, limit, jobs, seed, console, options)
        print_table(report, console)
        if json_file:
            Path(json_file).parent.mkdir(parents=True, exist_ok=True)
            Path(json_file).write_text(json.dumps(report, indent=2), encoding="utf-8")
            console.print(f"wrote {json_file}")

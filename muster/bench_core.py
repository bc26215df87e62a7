"""`muster bench core`: how the decision cores scale, on generated missions of growing size.

Per fleet size N: `muster sim` of `random_mission(K x N, N, seed)` (K = --tasks-per-robot),
each size in a child process of its own, so that its peak memory is its own and a size that
runs past --time-limit can be stopped (its row says so). Per size: wall time (mission and cores
set up, then the run), the sim time reached, events fed to the cores and decisions taken, both
per second of core time, the share of the run's wall time spent inside the decision cores,
inside the simulated world, and in the rest (the in-memory bus and the engine's loop), and the
peak resident memory of the process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path
from collections.abc import Callable
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from missions.generate import random_mission

from .errors import UsageError, user_errors
from . import inputs
from .planned_schedule import refuse_unsolved
from .sim.engine import SimOptions, Simulation
from .strategy_cli import argv as strategy_argv
from .strategy_cli import as_dict, opt_option, opts_file_option, strategy_option
from .strategy_cli import resolve as resolve_strategy

DEFAULT_LIMIT = 600.0  # wall s per size


PROGRESS_EVERY = 2.0  # wall s between the progress lines a size's child prints


def measure(tasks: int, robots: int, seed: int, strategy: str,
            progress: Callable[[dict], None] | None = None, options: object = None) -> dict:
    """One size, in this process: generate, set up the cores, run to the end. `progress`
    receives, every PROGRESS_EVERY wall s, how far the run got (a size stopped at its time
    limit is reported from the last of them). `options`: the strategy's (None: defaults)."""
    t0 = time.perf_counter()
    mission = random_mission(tasks, robots, seed=seed)
    sim = Simulation(mission, SimOptions(strategy=strategy, strategy_options=options,
                                         seed=seed, max_time=1e5))
    t1 = time.perf_counter()
    last = [t1]

    def each_step(s: Simulation) -> None:
        now = time.perf_counter()
        if progress is not None and (now - last[0] >= PROGRESS_EVERY or last[0] == t1):
            last[0] = now
            progress({"sim_time": round(s.net.now, 3), "events": s.core_events,
                      "setup_seconds": round(t1 - t0, 3),
                      "peak_memory_mb": round(_peak_rss_mb(), 1)})

    r = sim.run(each_step)
    run = time.perf_counter() - t1
    core, world = sim.core_seconds, sim.world_seconds
    return {"robots": robots, "tasks": tasks, "seed": seed, "strategy": strategy,
            "strategy_options": as_dict(strategy, options), "finished": True, "achieved": r.achieved,
            "makespan": round(r.makespan, 3) if r.achieved else None,
            "sim_time": round(sim.net.now, 3),
            "wall_seconds": round(run + t1 - t0, 3), "setup_seconds": round(t1 - t0, 3),
            "run_seconds": round(run, 3), "events": sim.core_events, "decisions": r.decisions,
            "events_per_second": round(sim.core_events / core, 1) if core else None,
            "decisions_per_second": round(r.decisions / core, 1) if core else None,
            "core_share": round(core / run, 3) if run else None,
            "world_share": round(world / run, 3) if run else None,
            "bus_share": round(max(0.0, run - core - world) / run, 3) if run else None,
            "peak_memory_mb": round(_peak_rss_mb(), 1), "messages_total": r.messages_total}


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # (KiB on Linux)


def child_argv(tasks: int, robots: int, seed: int, strategy: str,
                options: object = None) -> list[str]:
    """The command of a size's child: the strategy's options as `muster up` gives them to a
    robot (only those that differ from the defaults; the child resolves them again)."""
    return [sys.executable, "-m", "muster.bench_core", str(tasks), str(robots), str(seed),
            *strategy_argv(strategy, options)]


def measure_apart(tasks: int, robots: int, seed: int, strategy: str, limit: float,
                  options: object = None) -> dict:
    """`measure` in a child process, stopped (with its process group) after `limit` wall s."""
    cmd = child_argv(tasks, robots, seed, strategy, options)
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    started = time.perf_counter()
    try:
        out, err = child.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        out, err = _stop(child)  # (what it printed before is kept)
        row = {"robots": robots, "tasks": tasks, "seed": seed, "strategy": strategy,
               "strategy_options": as_dict(strategy, options), "finished": False, "achieved": False, "makespan": None,
               "wall_seconds": round(time.perf_counter() - started, 3)}
        lines = [json.loads(line) for line in (out or "").splitlines() if line.strip()]
        return {**(lines[-1] if lines else {}), **row}
    except BaseException:  # Ctrl-C: the child goes too
        _stop(child)
        raise
    if child.returncode != 0:
        raise UsageError(f"the {robots}-robot size failed (exit {child.returncode}): "
                         f"{err.strip().splitlines()[-1] if err.strip() else 'no output'}")
    return json.loads(out.strip().splitlines()[-1])


def _stop(child: subprocess.Popen) -> tuple[str, str]:
    try:
        os.killpg(child.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return child.communicate()


def parse_sizes(text: str) -> list[int]:
    return inputs.parse_sizes(text, minimum=1, example="100,300,1000")


def _table(rows: list[dict]) -> Table:
    t = Table(title="muster bench core: muster sim of random_mission(K x N, N)")
    t.add_column("measure")
    for r in rows:
        t.add_column(f"{r['robots']} robots", justify="right")

    def cell(r: dict, key: str, fmt: str = "{}") -> str:
        v = r.get(key)
        if not r["finished"] and key == "achieved":
            return "stopped"
        return "-" if v is None else fmt.format(v)

    lines = [("tasks", "tasks", "{}"), ("achieved", "achieved", "{}"),
             ("sim time reached (s)", "sim_time", "{:.1f}"),
             ("makespan (sim s)", "makespan", "{:.1f}"), ("wall s", "wall_seconds", "{:.1f}"),
             ("  set-up s", "setup_seconds", "{:.1f}"), ("  run s", "run_seconds", "{:.1f}"),
             ("events", "events", "{}"), ("decisions", "decisions", "{}"),
             ("events / core s", "events_per_second", "{:.0f}"),
             ("decisions / core s", "decisions_per_second", "{:.0f}"),
             ("share in cores", "core_share", "{:.0%}"),
             ("share in world", "world_share", "{:.0%}"),
             ("share in bus + loop", "bus_share", "{:.0%}"),
             ("peak memory MB", "peak_memory_mb", "{:.0f}"),
             ("messages", "messages_total", "{}")]
    for name, key, fmt in lines:
        t.add_row(name, *(cell(r, key, fmt) for r in rows))
    return t


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("core")
    def core(
        robots: str = typer.Option("100,300,1000", "--robots",
                                   help="Fleet sizes, comma-separated."),
        tasks_per_robot: int = typer.Option(3, "--tasks-per-robot",
                                            help="Tasks per robot in each mission."),
        tasks: Optional[int] = typer.Option(
            None, "--tasks", help="Tasks in every mission (instead of --tasks-per-robot)."),
        seed: int = typer.Option(3, "--seed"),
        strategy: str = strategy_option(),
        strategy_opt: list[str] = opt_option(),
        strategy_opts: Optional[str] = opts_file_option(),
        limit: float = typer.Option(DEFAULT_LIMIT, "--time-limit",
                                    help="Wall seconds per size; a size still running is "
                                         "stopped and reported as such."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the results JSON."),
    ) -> None:
        """How the decision cores scale: `muster sim` of generated missions at growing fleet
        sizes, each in a process of its own (wall time, events and decisions per second,
        where the time goes, peak memory).

        Example: muster bench core --robots 100,300 --tasks-per-robot 3 --json core.json
        """
        with user_errors():
            strategy, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
            refuse_unsolved("core", [(strategy, options)])
            sizes = parse_sizes(robots)
            if tasks_per_robot < 1 or (tasks is not None and tasks < 1):
                raise UsageError("--tasks-per-robot and --tasks: expected positive numbers")
            if not limit > 0:
                raise UsageError(f"--time-limit must be > 0, got {limit}")
            rows = []
            for n in sizes:
                k = tasks if tasks is not None else tasks_per_robot * n
                print(f"[core] {n} robots, {k} tasks: running (at most {limit:.0f} s)",
                      flush=True)
                rows.append(measure_apart(k, n, seed, strategy, limit, options))
                r = rows[-1]
                print(f"[core] {n} robots: " + (
                    f"{'achieved' if r['achieved'] else 'not achieved'} in "
                    f"{r['wall_seconds']:.1f} s" if r["finished"]
                    else f"stopped at the time limit ({r['wall_seconds']:.0f} s)"), flush=True)
        Console().print(_table(rows))
        if json_file:
            Path(json_file).parent.mkdir(parents=True, exist_ok=True)
            Path(json_file).write_text(json.dumps({"results": rows}, indent=2) + "\n",
                                       encoding="utf-8")


def child_main(args: list[str]) -> None:
    """The child of measure_apart (child_argv's arguments): one size, its row on stdout."""
    p = argparse.ArgumentParser(prog="muster.bench_core")
    for name in ("tasks", "robots", "seed"):
        p.add_argument(name, type=int)
    p.add_argument("--strategy", default="dptss")
    p.add_argument("--strategy-opt", action="append", default=[])
    a = p.parse_args(args)
    strategy, options = resolve_strategy(a.strategy, a.strategy_opt)
    print(json.dumps(measure(a.tasks, a.robots, a.seed, strategy, options=options,
                             progress=lambda row: print(json.dumps(row), flush=True))))


if __name__ == "__main__":
    child_main(sys.argv[1:])

"""`muster bench core`: how fast the decision core decides, on a generated mission.

Runs one `muster sim` of a random mission (default 100 tasks) and times the decision cores
alone: decisions per second (a decision = one pass of Algorithm 3 after a batch of events) and
events per second, over the wall time spent inside `DecisionCore.handle`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from missions.generate import random_mission

from .errors import UsageError, user_errors
from .inputs import check_strategy
from .sim.engine import SimOptions, Simulation


def measure(tasks: int, robots: int, seed: int, strategy: str) -> dict:
    mission = random_mission(tasks, robots, seed=seed)
    sim = Simulation(mission, SimOptions(strategy=strategy, seed=seed, max_time=1e5))
    t0 = time.perf_counter()
    r = sim.run()
    wall = time.perf_counter() - t0
    core = sim.core_seconds
    return {"tasks": tasks, "robots": robots, "seed": seed, "strategy": strategy,
            "achieved": r.achieved, "makespan": round(r.makespan, 3),
            "decisions": r.decisions, "core_events": sim.core_events,
            "core_seconds": round(core, 4), "wall_seconds": round(wall, 4),
            "decisions_per_second": round(r.decisions / core, 1) if core else None,
            "events_per_second": round(sim.core_events / core, 1) if core else None,
            "messages_total": r.messages_total}


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("core")
    def core(
        tasks: int = typer.Option(100, "--tasks", help="Tasks in the generated mission."),
        robots: int = typer.Option(20, "--robots", help="Robots in the generated mission."),
        seed: int = typer.Option(0, "--seed"),
        strategy: str = typer.Option("dptss", "--strategy", "-s"),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the result JSON."),
    ) -> None:
        """Decisions per second of the decision core on a generated mission.

        Example: muster bench core --tasks 100 --robots 20 --json core.json
        """
        with user_errors():
            if tasks < 1 or robots < 1:
                raise UsageError("--tasks and --robots: expected positive numbers")
            check_strategy(strategy)
            res = measure(tasks, robots, seed, strategy)
        t = Table(title=f"muster bench core: {tasks} tasks, {robots} robots ({strategy})")
        t.add_column("measure")
        t.add_column("value", justify="right")
        for k in ("achieved", "makespan", "decisions", "core_events", "core_seconds",
                  "decisions_per_second", "events_per_second", "messages_total",
                  "wall_seconds"):
            t.add_row(k, str(res[k]))
        Console().print(t)
        if json_file:
            Path(json_file).parent.mkdir(parents=True, exist_ok=True)
            Path(json_file).write_text(json.dumps(res, indent=2), encoding="utf-8")

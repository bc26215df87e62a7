"""The `muster sim` command as a plain function: load, simulate, write the run directory."""

from __future__ import annotations

import json
import time
from dataclasses import KW_ONLY, dataclass
from pathlib import Path

from rich.console import Console
from rich.table import Table

from missions.dump import dumps_mission

from ..errors import UsageError
from ..inputs import check_strategy, load_any, parse_kills
from ..planned_schedule import DEFAULT_SOLVE_SECONDS, needed, with_schedule
from ..strategy_cli import check_mission
from ..timeouts import DEFAULT_SIM_TIMEOUT
from .engine import SimOptions, SimResult, Simulation


@dataclass(frozen=True)
class SimRequest:
    mission: str
    _: KW_ONLY  # options by name only: a dozen in a row, by position, are easily misread
    robots: int | None = None
    strategy: str = "dptss"
    strategy_options: object = None  # (muster.strategy_cli.resolve)
    seed: int = 0
    kills: tuple[str, ...] = ()
    latency: float = 0.0
    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    duration_noise: float = 0.0
    travel_noise: float = 0.0
    max_time: float = DEFAULT_SIM_TIMEOUT  # sim s (--timeout)
    solve_seconds: float = DEFAULT_SOLVE_SECONDS  # planned without a schedule: solve first
    json_file: str | None = None
    run_dir: str | None = None


def _check(req: SimRequest) -> None:
    check_strategy(req.strategy)
    for name, p in (("--loss", req.loss), ("--duplicate", req.duplicate),
                    ("--reorder", req.reorder)):
        if not 0.0 <= p <= 1.0:
            raise UsageError(f"{name} {p}: expected a probability in [0, 1]")
    if req.latency < 0:
        raise UsageError(f"--latency {req.latency}: expected seconds >= 0")
    if not req.max_time > 0:
        raise UsageError(f"--timeout {req.max_time:g}: expected sim seconds > 0")
    if not 0.0 <= req.duration_noise < 1.0:
        raise UsageError(f"--duration-noise {req.duration_noise}: expected a value in [0, 1)")
    if not 0.0 <= req.travel_noise < 1.0:
        raise UsageError(f"--travel-noise {req.travel_noise}: expected a value in [0, 1)")


def _say(line: str) -> None:
    Console(stderr=True).print(line, markup=False, highlight=False)


def run_sim(req: SimRequest) -> tuple[SimResult, Path]:
    _check(req)
    mission = load_any(req.mission, req.robots)
    kills = parse_kills(list(req.kills), mission)
    options = req.strategy_options
    if not needed(req.strategy, options):
        check_mission(req.strategy, options, mission)  # (before the run directory)
    out = Path(req.run_dir) if req.run_dir else Path("runs") / (
        f"sim-{mission.id}-{req.seed}-{time.strftime('%Y%m%d-%H%M%S')}")
    out.mkdir(parents=True, exist_ok=True)
    # planned without a schedule: solved once, into the run directory (muster.planned_schedule)
    options = with_schedule(req.strategy, options, mission, out / "schedule.json",
                            req.solve_seconds, say=_say, where=req.mission)
    check_mission(req.strategy, options, mission)
    (out / "mission.toml").write_text(dumps_mission(mission), encoding="utf-8")
    latency = (0.0, req.latency) if req.latency > 0 else 0.0
    opts = SimOptions(strategy=req.strategy, strategy_options=options,
                      seed=req.seed, latency=latency, loss=req.loss,
                      duplicate=req.duplicate, reorder=req.reorder,
                      duration_noise=req.duration_noise, travel_noise=req.travel_noise,
                      kills=kills, max_time=req.max_time)
    result = Simulation(mission, opts, event_log=out / "events.jsonl").run()
    summary = result.summary()
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    if req.json_file:
        Path(req.json_file).parent.mkdir(parents=True, exist_ok=True)
        Path(req.json_file).write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return result, out


def print_summary(r: SimResult, out_dir: Path) -> None:
    c = Console()
    t = Table(title=f"muster sim: {r.mission} ({r.strategy}, {r.robots} robots, seed {r.seed})")
    t.add_column("")
    t.add_column("value", justify="right")
    t.add_row("achieved", "[green]yes[/green]" if r.achieved else "[red]no[/red]")
    t.add_row("makespan (sim s)", f"{r.makespan:.3f}" if r.achieved else "- (not achieved)")
    t.add_row("wall seconds", f"{r.wall_seconds:.3f}")
    t.add_row("messages", f"{r.messages_total} ({', '.join(f'{k} {v}' for k, v in r.messages.items())})")
    t.add_row("robots killed", ", ".join(f"{k['robot']}@{k['at']:g}" for k in r.killed) or "-")
    t.add_row("reallocations", str(r.reallocations))
    if not r.achieved and r.reason:
        t.add_row("why not achieved", r.reason)
    c.print(t)
    c.print(f"run directory: {out_dir}  (muster report {out_dir} --check)")

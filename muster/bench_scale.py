"""`muster bench scale`: real `muster up` runs of generated missions sized to the fleet.

For each fleet size N: `random_mission(2N, N, seed)` (precedence and coalitions; the arena
grows past 30 robots to keep each robot's floor, `missions.generate.arena_for`), one robot
killed per 10 (at least one) at seeded sim times within the first half of the run, the same
mission and kills in `muster sim` for the reference makespan, then `muster up` at --speed with
its own router, monitor, world and N agent processes. From what the run leaves (summary.json,
events.jsonl) and the launcher's readings of /proc: achievement, invariant violations,
makespan against the simulator's, wall time, allocation latency (a task ready with a free
suitable robot until its award, and from when the awarded robots were free, wall ms,
monitor.latency), death detection (SIGKILL to the
loss of the token at the launcher), allocation messages per allocated task (intent, auction,
bid, no_bid, award, join, leave) against the budget 2 + 2 x suitable robots and every message
but the telemetry (status, world_state) per task, the share of statuses in every message the
monitor heard, agents' PSS and CPU seconds. The robots of `muster up` and the cores of the
reference `muster sim` all run --strategy with its options (recorded in the JSON).
"""

from __future__ import annotations

import json
import random
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from missions.dump import dumps_mission
from missions.generate import random_mission
from missions.model import Mission
from monitor.events import read_events
from monitor.invariants import check, fillable
from monitor.latency import allocation_latencies, award_latencies, percentile

from . import inputs
from .bench_eta import about, expected_line, scale_minutes, up_run_minutes
from .errors import UsageError, user_errors
from .planned_schedule import refuse_unsolved
from .sim.engine import SimOptions, simulate
from .bench_runs import up_argv
from .strategy_cli import opt_option, opts_file_option, record, strategy_option
from .strategy_cli import resolve as resolve_strategy

TELEMETRY = ("status", "world_state", "body")
# The allocation conversation (docs/protocol.md §15), what the budget 2 + 2 x suitable robots
# per task is about; the world's task events and the body commands are counted apart.
ALLOCATION = ("intent", "auction", "bid", "no_bid", "award", "join", "leave")


def kills_for(mission: Mission, seed: int, horizon: float) -> list[tuple[str, float]]:
    """One kill per 10 robots (at least one): seeded robots, chosen so that the survivors can
    still fill every task's roles (a benchmark of recovery, not of infeasible missions), at
    seeded sim times within [0.15, 0.5] x horizon."""
    rng = random.Random(seed * 7919 + len(mission.robots))
    want = max(1, len(mission.robots) // 10)
    order = [r.id for r in mission.robots]
    rng.shuffle(order)
    alive, robots = set(order), []
    for r in order:
        if len(robots) == want:
            break
        if all(fillable(mission, t.id, alive - {r}) for t in mission.tasks):
            alive.discard(r)
            robots.append(r)
    return sorted(((r, round(rng.uniform(0.15, 0.5) * horizon, 1)) for r in robots),
                  key=lambda k: k[1])


def suitable_mean(mission: Mission) -> float:
    """Robots that can fill a role of a task, averaged over the tasks."""
    counts = [sum(any(mission.robot_type(r.id).has_all(ro.caps) for ro in t.roles)
                  for r in mission.robots) for t in mission.tasks]
    return sum(counts) / len(counts) if counts else 0.0


def measure(robots: int, seed: int, speed: float, timeout: float | None, work: Path,
            say=print, strategy: str = "dptss", options: object = None) -> dict:
    """One fleet size, end to end; returns its row. The reference `muster sim` runs the same
    strategy and options as the `muster up` it is compared with."""
    mission = random_mission(2 * robots, robots, seed=seed)
    path = work / f"{mission.id}.toml"
    path.write_text(dumps_mission(mission), encoding="utf-8")
    same = {"strategy": strategy, "strategy_options": options}
    free = simulate(mission, SimOptions(seed=seed, **same))
    kills = kills_for(mission, seed, free.makespan or 100.0)
    sim = simulate(mission, SimOptions(seed=seed, kills=tuple(kills), **same))
    limit = timeout or (120.0 + 2.0 * robots + 4.0 * (sim.makespan or 300.0) / speed)
    run_dir = work / f"run-{robots}"
    say(f"{robots} robots, {len(mission.tasks)} tasks, kills "
        f"{', '.join(f'{r}@{t:g}' for r, t in kills) or '-'}: muster sim {sim.makespan:.1f} s; "
        f"muster up at x{speed:g} (at most {limit:.0f} s wall)")
    argv = up_argv(path, run_dir, speed, seed, limit, kills, strategy, options)
    t0 = time.monotonic()
    done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if not (run_dir / "summary.json").exists():
        raise UsageError(f"muster up of {robots} robots left no summary (exit "
                         f"{done.returncode}):\n{done.stdout[-2000:]}")
    s = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    events = read_events(run_dir / "events.jsonl") if (run_dir / "events.jsonl").exists() \
        else []
    return row(mission, s, events, sim.makespan if sim.achieved else None,
               time.monotonic() - t0)


def row(mission: Mission, s: dict, events: list[dict], sim_makespan: float | None,
        wall: float) -> dict:
    """The benchmark's figures for one run (summary and event log of `muster up`)."""
    violations = check(events, mission) if events else []
    since = s.get("started_wall")
    lat = [x * 1000.0 for x in allocation_latencies(events, mission, since)]
    formed = [x * 1000.0 for x in award_latencies(events, mission, since)]
    det = [k["detection_ms"] for k in s.get("killed", []) if k.get("detection_ms") is not None]
    msgs = s.get("messages", {})
    total = sum(msgs.values())
    allocation = sum(v for k, v in msgs.items() if k in ALLOCATION)
    protocol = sum(v for k, v in msgs.items() if k not in TELEMETRY)
    allocated = len({e["task"] for e in events if e["kind"] == "award"}) or len(mission.tasks)
    agents = [u for u in s.get("resources", {}).values() if u.get("role") == "agent"]
    pss = [u["pss_mb_max"] for u in agents if u.get("samples")]
    cpu = [u["cpu_seconds"] for u in agents]
    makespan = s.get("makespan")
    return {
        "robots": len(mission.robots), "tasks": len(mission.tasks),
        "achieved": bool(s.get("achieved")), "reason": s.get("reason", ""),
        "invariant_violations": len(violations),
        "violations": [str(v) for v in violations][:10],
        "makespan": makespan, "sim_makespan": sim_makespan,
        "makespan_ratio": round(makespan / sim_makespan, 3)
        if makespan and sim_makespan else None,
        "wall_seconds": round(wall, 1),
        "alloc_latency_ms": {"median": _r(statistics.median(lat) if lat else None),
                             "p99": _r(percentile(lat, 0.99)), "n": len(lat)},
        "award_latency_ms": {"median": _r(statistics.median(formed) if formed else None),
                             "p99": _r(percentile(formed, 0.99)), "n": len(formed)},
        "detection_ms": {"median": _r(statistics.median(det) if det else None),
                         "max": _r(max(det) if det else None), "n": len(det)},
        "messages_per_task": _r(allocation / allocated),
        "message_budget_per_task": _r(2 + 2 * suitable_mean(mission)),
        "non_telemetry_messages_per_task": _r(protocol / allocated),
        "status_share": round(msgs.get("status", 0) / total, 4) if total else None,
        "agent_pss_mb": {"median": _r(statistics.median(pss) if pss else None),
                         "max": _r(max(pss) if pss else None)},
        "cpu_seconds_per_agent": _r(statistics.mean(cpu) if cpu else None),
        "link_cuts": len(s.get("link_cuts", [])),
        "run_dir": s.get("run_dir", ""),
    }


def _r(x: float | None, nd: int = 1) -> float | None:
    return None if x is None else round(x, nd)


def _table(rows: list[dict]) -> Table:
    """One column per fleet size, one row per figure (there are more figures than sizes)."""
    t = Table(title="muster bench scale")
    t.add_column("robots")
    for r in rows:
        t.add_column(str(r["robots"]), justify="right")

    def f(x, nd=1):
        return "-" if x is None else f"{x:.{nd}f}"

    def pair(d: dict, a: str, b: str) -> str:
        return f"{f(d[a])} / {f(d[b])}"
    lines = [
        ("tasks", lambda r: str(r["tasks"])),
        ("achieved", lambda r: "yes" if r["achieved"] else "no"),
        ("invariant violations", lambda r: str(r["invariant_violations"])),
        ("makespan / muster sim (s)", lambda r: f"{f(r['makespan'])} / {f(r['sim_makespan'])}"),
        ("makespan ratio", lambda r: f(r["makespan_ratio"], 3)),
        ("wall seconds", lambda r: f(r["wall_seconds"], 0)),
        ("alloc latency ms med / p99", lambda r: pair(r["alloc_latency_ms"], "median", "p99")),
        ("award latency ms med / p99", lambda r: pair(r["award_latency_ms"], "median", "p99")),
        ("detection ms med / max", lambda r: pair(r["detection_ms"], "median", "max")),
        ("allocation msgs/task (budget)", lambda r: f"{f(r['messages_per_task'])} "
                                                    f"({f(r['message_budget_per_task'])})"),
        ("non-telemetry msgs/task", lambda r: f(r["non_telemetry_messages_per_task"])),
        ("status share %", lambda r: f(None if r["status_share"] is None
                                       else 100 * r["status_share"])),
        ("agent PSS MB med / max", lambda r: pair(r["agent_pss_mb"], "median", "max")),
        ("CPU s per agent", lambda r: f(r["cpu_seconds_per_agent"])),
        ("link cuts", lambda r: str(r["link_cuts"])),
    ]
    for name, cell in lines:
        t.add_row(name, *(cell(r) for r in rows))
    return t


def parse_sizes(text: str) -> list[int]:
    return inputs.parse_sizes(text, minimum=2, example="10,30,50")


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("scale")
    def scale(
        robots: str = typer.Option("10,30,50,100", "--robots",
                                   help="Fleet sizes, comma-separated (2 tasks per robot)."),
        seed: int = typer.Option(1, "--seed", help="Seed of the missions, kills and worlds."),
        strategy: str = strategy_option(),
        strategy_opt: list[str] = opt_option(),
        strategy_opts: Optional[str] = opts_file_option(),
        speed: float = typer.Option(5.0, "--speed", help="Sim seconds per wall second."),
        timeout: Optional[float] = typer.Option(
            None, "--timeout", help="Wall seconds per run (default: from the sim's makespan)."),
        keep: Optional[str] = typer.Option(
            None, "--keep", help="Keep the missions and run directories here."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the results JSON."),
    ) -> None:
        """Real runs at growing fleet sizes: achievement, invariants, makespan against
        `muster sim`, allocation latency, death detection, traffic, memory (PSS), CPU.

        Takes about a minute per size up to 30 robots on 2 cores, 2-7 min at 50, far longer at
        100; each size says what it runs, and its wall-time bound, as it starts. Example:

            muster bench scale --robots 10,30 --json scale.json
        """
        with user_errors():
            strategy, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
            refuse_unsolved("scale", [(strategy, options)])
            sizes = parse_sizes(robots)
            if not speed > 0:
                raise UsageError(f"--speed must be > 0, got {speed}")
            if keep:
                taken = [f"run-{n}" for n in sizes if (Path(keep) / f"run-{n}").exists()]
                if taken:  # (muster up refuses a run directory that exists, and the old
                    # summary would then have been read as this run's)
                    raise UsageError(f"--keep {keep}: {', '.join(taken)} already there from "
                                     "an earlier bench; move it away or keep elsewhere")
            each = ", ".join(f"{n} robots ~{about(up_run_minutes(n, speed))}" for n in sizes)
            print(expected_line(scale_minutes(sizes, speed), f"{each}; from runs at --speed 5 "
                                "on 2 cores"), flush=True)
            out: list[dict] = []
            with tempfile.TemporaryDirectory(prefix="muster-scale-") as tmp:
                work = Path(keep) if keep else Path(tmp)
                work.mkdir(parents=True, exist_ok=True)
                for n in sizes:
                    out.append(measure(n, seed, speed, timeout, work,
                                       say=lambda line: print(f"[scale] {line}", flush=True),
                                       strategy=strategy, options=options))
                    if not keep:
                        for r in out:
                            r["run_dir"] = ""  # gone with the temporary directory
            Console().print(_table(out))
            if json_file:
                Path(json_file).parent.mkdir(parents=True, exist_ok=True)
                doc = {**record(strategy, options), "results": out}
                Path(json_file).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")

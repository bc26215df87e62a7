"""`muster bench failover`: seeded `muster up` runs under kills and disruptions.

Run i of K takes the mission (`--mission`, else `random_mission(2N, N, seed + i)`), SIGKILLs
up to --kill-fraction of its fleet at seeded sim times in the first 60 % of its `muster sim`
makespan, and adds one disruption in turn: the monitor killed and restarted, the router
restarted, an agent frozen with SIGSTOP for twice its link lease (seen lost, its tasks freed;
it rejoins on SIGCONT), and a rogue signing as an agent that floods duplicate, stale,
reordered, foreign-version and malformed messages. Each run is feasible when the survivors of
its kills can still fill every task's roles. Every run's event log goes through the invariant
checker; the figures are those of `muster up`'s summary (detection: SIGKILL or SIGSTOP to the
token's loss at the launcher; reassignment: SIGKILL to the freed task's next award). Every
run's robots, and the `muster sim` that times its kills, run --strategy with its options
(recorded in the JSON).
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
from monitor.latency import percentile
from protocol.zenoh_config import DEFAULT_LEASE_MS

from . import bench_runs
from .bench_eta import about, expected_line, failover_minutes, up_run_minutes
from .errors import UsageError, user_errors
from .inputs import load_any
from .planned_schedule import refuse_unsolved
from .sim.engine import SimOptions, simulate
from .strategy_cli import opt_option, opts_file_option, record, strategy_option
from .strategy_cli import resolve as resolve_strategy

DISRUPTIONS = ("restart:monitor", "restart:router", "freeze", "flood")
FREEZE_WALL = 2.0 * DEFAULT_LEASE_MS / 1000.0  # s: frozen long enough to be seen lost


def plan_run(mission: Mission, i: int, seed: int, fraction: float, speed: float,
             horizon: float) -> tuple[list[tuple[str, float]], str, bool]:
    """Kills, the disruption spec and feasibility of run `i`."""
    rng = random.Random(seed * 1000 + i)
    robots = [r.id for r in mission.robots]
    want = rng.randint(1, max(1, int(fraction * len(robots)))) if len(robots) > 1 else 0
    # Victims drawn at random among those whose loss leaves the mission feasible (a kill that
    # makes it impossible tests nothing but the stall detection), as many as that allows.
    order = robots[:]
    rng.shuffle(order)
    alive, victims = set(robots), []
    for r in order:
        if len(victims) < want and all(fillable(mission, t.id, alive - {r})
                                       for t in mission.tasks):
            alive.discard(r)
            victims.append(r)
    kills = sorted(((r, round(rng.uniform(0.1, 0.6) * horizon, 1)) for r in victims),
                   key=lambda k: k[1])
    survivors = [r for r in robots if r in alive]
    feasible = all(fillable(mission, t.id, alive) for t in mission.tasks)
    kind = DISRUPTIONS[i % len(DISRUPTIONS)]
    at = round(rng.uniform(0.15, 0.5) * horizon, 1)
    if kind in ("freeze", "flood"):
        who = rng.choice(survivors)
        span = max(10.0, FREEZE_WALL * speed) if kind == "freeze" else max(10.0, 3.0 * speed)
        spec = f"{kind}:{who}@{at:g}+{span:g}"
    else:
        spec = f"{kind}@{at:g}"
    return kills, spec, feasible


def up_argv(path: Path, run_dir: Path, speed: float, seed: int, limit: float, fault: str,
            kills: list[tuple[str, float]], strategy: str = "dptss",
            options: object = None) -> list[str]:
    """The `muster up` command of one run, with its fault (muster.bench_runs.up_argv)."""
    return bench_runs.up_argv(path, run_dir, speed, seed, limit, kills, strategy, options,
                              extra=("--fault", fault))


def one_run(mission: Mission, i: int, seed: int, fraction: float, speed: float,
            work: Path, say, strategy: str = "dptss", options: object = None) -> dict:
    path = work / f"mission-{i}.toml"
    path.write_text(dumps_mission(mission), encoding="utf-8")
    # (the sim that times the kills runs the strategy of the run it plans)
    free = simulate(mission, SimOptions(seed=seed + i, strategy=strategy,
                                        strategy_options=options))
    horizon = free.makespan if free.achieved else 200.0
    kills, spec, feasible = plan_run(mission, i, seed, fraction, speed, horizon)
    limit = 120.0 + 2.0 * len(mission.robots) + 6.0 * horizon / speed
    run_dir = work / f"run-{i}"
    say(f"run {i + 1}: {mission.id}, kills {', '.join(f'{r}@{t:g}' for r, t in kills) or '-'}"
        f", {spec}{'' if feasible else ' (infeasible after the kills)'}")
    argv = up_argv(path, run_dir, speed, seed + i, limit, spec, kills, strategy, options)
    t0 = time.monotonic()
    done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - t0
    if not (run_dir / "summary.json").exists():
        raise UsageError(f"muster up (run {i + 1}) left no summary (exit {done.returncode}):\n"
                         f"{done.stdout[-2000:]}")
    s = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    events = read_events(run_dir / "events.jsonl") if (run_dir / "events.jsonl").exists() \
        else []
    violations = [str(v) for v in check(events, mission)] if events else []
    if not feasible:  # the surviving fleet cannot do it: not achieving it is right
        violations = [v for v in violations if not v.startswith("[feasible-achieved]")]
    rejected = _last_rejected(events)
    return {"run": i + 1, "mission": mission.id, "robots": len(mission.robots),
            "feasible": feasible, "achieved": bool(s.get("achieved")),
            "reason": s.get("reason", ""), "kills": s.get("killed", []),
            "faults": s.get("faults", []), "invariant_violations": violations,
            "rejected_messages": rejected, "makespan": s.get("makespan"),
            "wall_seconds": round(wall, 1)}


def _last_rejected(events: list[dict]) -> int:
    last = next((e for e in reversed(events) if e["kind"] == "messages"), None)
    return sum(last.get("rejected", {}).values()) if last else 0


def _stats(values: list[float]) -> dict:
    return {"median": _r(statistics.median(values) if values else None),
            "p95": _r(percentile(values, 0.95)), "max": _r(max(values) if values else None),
            "n": len(values)}


def _r(x: float | None) -> float | None:
    return None if x is None else round(x, 1)


def campaign(runs: list[dict]) -> dict:
    det = [k["detection_ms"] for r in runs for k in r["kills"] if k.get("detection_ms")]
    rea = [k["reassign_ms"] for r in runs for k in r["kills"] if k.get("reassign_ms")]
    stop = [f["detected_ms"] for r in runs for f in r["faults"]
            if f.get("kind") == "freeze" and f.get("detected_ms") is not None]
    return {"runs": len(runs), "achieved": sum(r["achieved"] for r in runs),
            "feasible": sum(r["feasible"] for r in runs),
            "feasible_achieved": sum(r["achieved"] for r in runs if r["feasible"]),
            "invariant_violations": sum(len(r["invariant_violations"]) for r in runs),
            "kills": sum(len(r["kills"]) for r in runs),
            "detection_ms": _stats(det), "reassign_ms": _stats(rea),
            "sigstop_detection_ms": _stats(stop),
            "rejected_messages": sum(r["rejected_messages"] for r in runs),
            "wall_seconds": round(sum(r["wall_seconds"] for r in runs), 1),
            "results": runs}


def _table(c: dict) -> Table:
    t = Table(title="muster bench failover")
    for col in ("run", "kills", "disruption", "ok", "viol.", "detect ms", "reassign ms",
                "rejected", "wall s"):
        t.add_column(col, justify="right")
    for r in c["results"]:
        det = [k["detection_ms"] for k in r["kills"] if k.get("detection_ms") is not None]
        rea = [k["reassign_ms"] for k in r["kills"] if k.get("reassign_ms") is not None]
        f = r["faults"][0] if r["faults"] else {}
        extra = f" {f['detected_ms']:.0f} ms" if f.get("detected_ms") is not None else ""
        ok = ("achieved" if r["achieved"] else "no") + ("" if r["feasible"] else " (infeasible)")
        t.add_row(str(r["run"]), str(len(r["kills"])), f.get("fault", "-").split("@")[0] + extra,
                  ok, str(len(r["invariant_violations"])),
                  ", ".join(f"{x:.0f}" for x in det) or "-",
                  ", ".join(f"{x:.0f}" for x in rea) or "-", str(r["rejected_messages"]),
                  f"{r['wall_seconds']:.0f}")
    return t


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("failover")
    def failover(
        mission: Optional[str] = typer.Option(
            None, "--mission", help="Mission file (default: a generated mission per run)."),
        robots: int = typer.Option(8, "--robots", help="Fleet size (2 tasks per robot when "
                                                       "generated)."),
        runs: int = typer.Option(10, "--runs", help="How many runs."),
        kill_fraction: float = typer.Option(0.5, "--kill-fraction",
                                            help="At most this fraction of the fleet killed."),
        seed: int = typer.Option(1, "--seed"),
        strategy: str = strategy_option(),
        strategy_opt: list[str] = opt_option(),
        strategy_opts: Optional[str] = opts_file_option(),
        speed: float = typer.Option(5.0, "--speed", help="Sim seconds per wall second."),
        keep: Optional[str] = typer.Option(None, "--keep", help="Keep the run directories."),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the results JSON."),
    ) -> None:
        """Seeded `muster up` runs with agents SIGKILLed and one disruption each (monitor or
        router restart, an agent frozen, a rogue flooding): achievement, invariants,
        detection and reassignment times, rejected messages.

        About a minute per run at 8 robots. Example:

            muster bench failover --robots 8 --runs 10 --json failover.json
        """
        with user_errors():
            strategy, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
            refuse_unsolved("failover", [(strategy, options)])
            if runs < 1 or robots < 2:
                raise UsageError("--runs must be at least 1 and --robots at least 2")
            if not 0.0 < kill_fraction <= 1.0:
                raise UsageError(f"--kill-fraction must be in (0, 1], got {kill_fraction}")
            if not speed > 0:
                raise UsageError(f"--speed must be > 0, got {speed}")
            fixed = load_any(mission, robots) if mission else None
            size = len(fixed.robots) if fixed else robots
            print(expected_line(failover_minutes(size, runs, speed),
                                f"{runs} runs of {size} robots at --speed {speed:g}, "
                                f"~{about(up_run_minutes(size, speed))} each; from runs at "
                                "--speed 5 on 2 cores"), flush=True)
            out = []
            with tempfile.TemporaryDirectory(prefix="muster-failover-") as tmp:
                work = Path(keep) if keep else Path(tmp)
                work.mkdir(parents=True, exist_ok=True)
                for i in range(runs):
                    m = fixed or random_mission(2 * robots, robots, seed=seed + i)
                    out.append(one_run(m, i, seed, kill_fraction, speed, work,
                                       say=lambda s: print(f"[failover] {s}", flush=True),
                                       strategy=strategy, options=options))
            c = {**campaign(out), **record(strategy, options)}
            Console().print(_table(c))
            Console().print(
                f"runs {c['runs']}: feasible {c['feasible']}, achieved {c['achieved']} "
                f"({c['feasible_achieved']} of the feasible), violations "
                f"{c['invariant_violations']}; detection median {c['detection_ms']['median']} "
                f"ms, SIGSTOP detection median {c['sigstop_detection_ms']['median']} ms, "
                f"reassignment median {c['reassign_ms']['median']} ms; rejected "
                f"{c['rejected_messages']}", markup=False)
            if json_file:
                Path(json_file).parent.mkdir(parents=True, exist_ok=True)
                Path(json_file).write_text(json.dumps(c, indent=2) + "\n", encoding="utf-8")

"""`muster report RUN_DIR`: a run's summary, plots and invariant check, from its directory.

Works on `muster up` runs and on `muster sim` runs alike: both write events.jsonl and
mission.toml (summary.json is optional). Plots go into the run directory: gantt.png (tasks per
robot to the run's end, coalitions, hand-overs, kills, revives, stalls: monitor.gantt) and
trajectories.png (robot tracks from the log's `pose` records, boxes and items from its
`object` records, death spots: world.trajectories; skipped with a note when the log has no
poses).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Optional

import typer

from .errors import EXIT_BAD_INPUT, EXIT_NOT_ACHIEVED, EXIT_OK, UsageError, user_errors


@dataclass
class Report:
    run_dir: Path
    summary: dict[str, Any]
    path_length: dict[str, float]
    path_source: str  # "world" (muster sim's exact distances) or "poses" (the log's samples)
    messages_per_task: dict[str, dict[str, int]]
    recoveries: list[dict[str, Any]]
    launcher_kills: list[dict[str, Any]]
    plots: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    violations: list[str] | None = None

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["run_dir"] = str(self.run_dir)
        return d


def load_run(run_dir: str | Path):
    """(events, mission, saved summary or {}) of a run directory; UsageError/MissionError."""
    from missions.loader import load_mission
    from monitor.events import read_events

    rd = Path(run_dir)
    if not rd.is_dir():
        raise UsageError(f"{rd}: no such run directory")
    if not (rd / "events.jsonl").is_file():
        raise UsageError(f"{rd}: no events.jsonl (not a run directory of muster up or sim)")
    if not (rd / "mission.toml").is_file():
        raise UsageError(f"{rd}: no mission.toml (the mission as run is needed)")
    try:
        events = read_events(rd / "events.jsonl")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"{rd / 'events.jsonl'}: unreadable ({exc})") from None
    if not events:
        raise UsageError(f"{rd / 'events.jsonl'}: no event records")
    mission = load_mission(rd / "mission.toml")
    saved: dict[str, Any] = {}
    if (rd / "summary.json").is_file():
        try:
            saved = json.loads((rd / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            saved = {}
    return events, mission, saved if isinstance(saved, dict) else {}


def build_report(run_dir: str | Path, *, check: bool = False, plots: bool = True) -> Report:
    from monitor import metrics
    from monitor.invariants import check as check_invariants
    from monitor.summary import summarize

    events, mission, saved = load_run(run_dir)
    rd = Path(run_dir)
    summary = summarize(events, mission)
    if not summary["wall_seconds"] and saved.get("wall_seconds"):
        summary["wall_seconds"] = saved["wall_seconds"]  # muster sim measures it itself
    tr = metrics.tracks(events)
    exact = saved.get("path_length")
    report = Report(
        rd, summary,
        path_length=exact if isinstance(exact, dict) and exact else metrics.path_lengths(tr),
        path_source="world" if isinstance(exact, dict) and exact else "poses",
        messages_per_task=metrics.messages_per_task(events),
        recoveries=[asdict(r) for r in metrics.recoveries(events)],
        launcher_kills=[k for k in saved.get("killed", []) if isinstance(k, dict)
                        and ("detection_ms" in k or "reassign_ms" in k)])
    if plots:
        _plots(report, events, mission, tr, saved)
    if check:
        report.violations = [str(v) for v in check_invariants(events, mission)]
    return report


def _plots(report: Report, events, mission, tr, saved: dict[str, Any]) -> None:
    from monitor.gantt import plot_gantt

    from .stall import run_stall_bound

    # The launcher's own bound (the one it ran with, --stall-timeout, when its summary says),
    # so the shaded stalls are the spans `muster up` would stop for; and its reason, which
    # the monitor it stopped could not know.
    bound = saved.get("stall_bound")
    if not isinstance(bound, (int, float)) or isinstance(bound, bool):
        bound = run_stall_bound(mission)
    reason = saved.get("reason") if isinstance(saved.get("reason"), str) else ""
    report.plots.append(str(plot_gantt(events, mission, report.run_dir / "gantt.png",
                                       stall_bound=float(bound), reason=reason)))
    moved = {r: pts for r, pts in tr.items() if len({(p[1], p[2]) for p in pts}) > 1}
    if not moved:
        report.notes.append("trajectories.png skipped: the log has no robot movement "
                            "(no pose records, or a zero-travel mission)")
        return
    from monitor.metrics import death_spots, object_tracks
    from world.trajectories import plot_trajectories

    starts = {r.id: (r.pose[0], r.pose[1]) for r in mission.robots}
    report.plots.append(str(plot_trajectories(
        mission, tr, report.run_dir / "trajectories.png", f"{mission.id}: trajectories",
        objects=object_tracks(events), deaths=death_spots(events, starts))))


def print_report(r: Report) -> None:
    from rich.console import Console
    from rich.table import Table

    s = r.summary
    c = Console()
    t = Table(title=f"muster report: {s['mission']} ({s['strategy'] or '?'}, {s['robots']} "
                    f"robots, seed {s['seed']})", title_justify="left")
    t.add_column("")
    t.add_column("value", overflow="fold")
    t.add_row("achieved", "[green]yes[/green]" if s["achieved"] else "[red]no[/red]")
    done = sum(1 for x in s["tasks"] if x["state"] == "achieved")
    t.add_row("tasks", f"{done}/{len(s['tasks'])}")
    t.add_row("makespan (sim s)", "- (not achieved)" if s["makespan"] is None
              else f"{s['makespan']:.3f}")
    t.add_row("wall seconds", f"{s['wall_seconds']:.3f}")
    t.add_row("messages", f"{s['messages_total']} (" + ", ".join(
        f"{k} {v}" for k, v in s["messages"].items()) + ")")
    t.add_row("reallocations", str(s["reallocations"]))
    t.add_row(f"path length (m, {r.path_source})", ", ".join(
        f"{k} {v:.1f}" for k, v in r.path_length.items()) or "-")
    for k in r.recoveries:
        unit = "s wall" if k["clock"] == "wall" else "sim s"
        det = f"{k['detection_s']:.3f} {unit}" if k["detection_s"] is not None else "-"
        re = (f"{k['reassign_s']:.3f} {unit} ({', '.join(k['reassigned'])})"
              if k["reassign_s"] is not None else "not reassigned")
        when = k["killed_t"] if k["killed_t"] is not None else k["dead_t"]
        t.add_row(f"death of {k['robot']} @ {when:.2f}", f"detected {det}; reassigned {re}")
    for k in r.launcher_kills:
        t.add_row(f"kill of {k.get('robot')} (launcher)",
                  f"detection {k.get('detection_ms')} ms, reassign {k.get('reassign_ms')} ms")
    c.print(t)
    tt = Table(title="tasks", title_justify="left")
    for col in ("task", "state", "start", "end", "coalition", "messages by type"):
        tt.add_column(col, overflow="fold")
    for x in s["tasks"]:
        per = r.messages_per_task.get(x["id"], {})
        tt.add_row(x["id"], x["state"], _f(x["start"]), _f(x["end"]), ", ".join(x["coalition"]),
                   ", ".join(f"{k} {v}" for k, v in per.items()) or "-")
    c.print(tt)
    for p in r.plots:
        c.print(f"plot: {p}")
    for n in r.notes:
        c.print(f"note: {n}")
    if r.violations is not None:
        if r.violations:
            c.print(f"[red]invariants: {len(r.violations)} violation(s)[/red]")
            for v in r.violations:
                c.print(f"  {v}", markup=False)
        else:
            c.print("[green]invariants: all hold[/green]")


def _f(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def report(
    run_dir: str = typer.Argument(..., help="Run directory (runs/<...>) of muster up or sim."),
    check: bool = typer.Option(False, "--check", help="Check the invariants "
                                                      "(docs/architecture.md §9): exit 0 if all "
                                                      "hold, 1 otherwise."),
    json_file: Optional[str] = typer.Option(None, "--json", help="Write the report as JSON."),
    no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG plots."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """Summarize a run: achievement, makespan, path lengths, messages per task, reallocations,
    death detection and reassignment times; writes gantt.png and trajectories.png into it.

    Example: muster report runs/sim-smoke-0-20250101-120000 --check
    """
    with user_errors(verbose):
        r = build_report(run_dir, check=check, plots=not no_plots)
        if json_file:
            try:
                Path(json_file).parent.mkdir(parents=True, exist_ok=True)
                Path(json_file).write_text(json.dumps(r.to_json(), indent=2) + "\n",
                                           encoding="utf-8")
            except OSError as exc:
                raise UsageError(f"--json {json_file}: cannot write ({exc.strerror})") from None
    print_report(r)
    if check:
        raise typer.Exit(EXIT_NOT_ACHIEVED if r.violations else EXIT_OK)


EXIT_CODES = (EXIT_OK, EXIT_NOT_ACHIEVED, EXIT_BAD_INPUT)


def register(app: typer.Typer) -> None:
    app.command("report")(report)

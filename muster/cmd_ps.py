"""`muster ps` (the processes of a run) and `muster logs NAME` (one's log), as docker compose
has them. Both read the run directory alone (the latest under runs/ unless --run-dir), so they
work on a finished run too."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors


def _run(run_dir: str | None):
    from .rundir import RunDir, latest_run

    return RunDir(Path(run_dir)) if run_dir else latest_run()


def ps(
    run_dir: Optional[str] = typer.Option(
        None, "--run-dir", help="The run's directory (default: the latest under runs/)."),
    as_json: bool = typer.Option(False, "--json", help="Print the rows as JSON."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """The processes of a run: name, role, pid, state, CPU and memory (PSS).

    State: running, sleeping, stopped (SIGSTOP), zombie while the recorded process holds its
    pid; killed (the run killed it) or exited once it is gone. CPU % is over the process's
    life, as ps(1) shows it. Example: muster ps --json
    """
    from .run_ps import ps_report

    with user_errors(verbose):
        rd = _run(run_dir)
        report = ps_report(rd, rd.read_table())
    if as_json:
        print(json.dumps(report, indent=2))
        return
    _print_ps(report)


def _print_ps(report: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    def num(x: float | None, fmt: str) -> str:
        return "-" if x is None else format(x, fmt)

    state = report["state"]
    if state == "running":
        state += f" (launcher pid {report['launcher']['pid']})"
    console = Console()
    console.print(f"{report['run_dir']} (mission {report['mission']}): {state}", markup=False,
                  highlight=False, soft_wrap=True)
    t = Table(box=None, header_style="bold")
    for col, right in (("name", False), ("role", False), ("pid", True), ("state", False),
                       ("CPU s", True), ("CPU %", True), ("PSS MB", True)):
        t.add_column(col, justify="right" if right else "left")
    for r in report["processes"]:
        name = r["name"] + (f" (revived {r['revived']}x)" if r["revived"] else "")
        t.add_row(name, r["role"], str(r["pid"]), r["state"], num(r["cpu_seconds"], ".1f"),
                  num(r["cpu_percent"], ".1f"), num(r["pss_mb"], ".1f"))
    console.print(t)


def logs(
    name: str = typer.Argument(..., help="Process name: router, world, monitor or a robot id."),
    follow: bool = typer.Option(False, "--follow", "-f", help="Keep printing what it writes "
                                "until Ctrl-C or the run is over."),
    tail: Optional[int] = typer.Option(None, "--tail", "-n",
                                       help="Only the last N lines (default: all)."),
    run_dir: Optional[str] = typer.Option(
        None, "--run-dir", help="The run's directory (default: the latest under runs/)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """Print the log of one process of a run (logs/NAME.log); -f follows it.

    Example: muster logs r3 -f --tail 20
    """
    from .run_logs import copy_from, follow as follow_log, log_path, tail_start

    with user_errors(verbose):
        if tail is not None and tail < 0:
            raise UsageError(f"--tail {tail}: expected a number of lines >= 0")
        rd = _run(run_dir)
        path = log_path(rd, name)
        start = 0 if tail is None else tail_start(path, tail)
    out = sys.stdout.buffer

    def write(chunk: bytes) -> None:
        out.write(chunk)
        out.flush()

    if not follow:
        copy_from(path, start, write)
        return
    try:
        follow_log(path, start, write, over=_run_over(rd))
    except KeyboardInterrupt:  # Ctrl-C is how one stops following: not an error
        pass


def _run_over(rd):
    """A test of whether the run's launcher is gone: it stops every process before it exits,
    so after that no log grows (a run directory without pids.json: over already)."""
    from .active_run import launcher_running

    try:
        table = rd.read_table()
    except UsageError:
        return lambda: True
    return lambda: not launcher_running(table)


def register(app: typer.Typer) -> None:
    app.command("ps")(ps)
    app.command("logs")(logs)

"""`muster kill ROBOT` and `muster revive ROBOT`: crash and restart one agent of a running run."""

from __future__ import annotations

from typing import Optional

import typer

from .errors import user_errors


def kill(
    robot: str = typer.Argument(..., help="Robot id (or `monitor`) of the running run."),
    run_dir: Optional[str] = typer.Option(
        None, "--run-dir", help="The run's directory (default: the latest under runs/)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """SIGKILL one robot's process group, as a crash; the others must recover.

    Example: muster kill r3 --run-dir runs/warehouse-20260101-120000
    """
    from .control import kill as kill_one

    with user_errors(verbose):
        info = kill_one(robot, run_dir)
    print(f"killed {info.name} (pid {info.pid}, process group {info.pgid})")


def revive(
    robot: str = typer.Argument(..., help="Robot id (or `monitor`) to start again."),
    run_dir: Optional[str] = typer.Option(
        None, "--run-dir", help="The run's directory (default: the latest under runs/)."),
    timeout: float = typer.Option(30.0, "--timeout", help="Wall seconds to wait for it."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """Start a killed robot again with the same command line; it rebuilds its beliefs from
    its peers' and the world's snapshots and rejoins. Waits until its token is seen.

    Example: muster revive r3
    """
    from .control import revive as revive_one

    with user_errors(verbose):
        info = revive_one(robot, run_dir, timeout)
    print(f"revived {info.name} (pid {info.pid}), log {info.log}")


def register(app: typer.Typer) -> None:
    app.command("kill")(kill)
    app.command("revive")(revive)

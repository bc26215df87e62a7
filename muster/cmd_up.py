"""`muster up`: run a mission with one OS process per robot, the world, the monitor, a router."""

from __future__ import annotations

from typing import Optional

import typer

from .errors import user_errors
from .planned_schedule import DEFAULT_SOLVE_SECONDS, SOLVE_SECONDS_HELP
from .strategy_cli import opt_option, opts_file_option, strategy_option
from .strategy_cli import resolve as resolve_strategy
from .timeouts import DEFAULT_TIMEOUT


def up(
    mission: str = typer.Argument(..., help="Mission file (.toml) or PSPLIB instance (.sm)."),
    robots: Optional[int] = typer.Option(None, "--robots", "-n",
                                         help="Override the fleet size (r1..rN)."),
    strategy: str = strategy_option(),
    strategy_opt: list[str] = opt_option(),
    strategy_opts: Optional[str] = opts_file_option(),
    speed: float = typer.Option(1.0, "--speed", help="Sim seconds per wall second."),
    seed: int = typer.Option(0, "--seed", help="Seed of the world's random choices."),
    headless: bool = typer.Option(False, "--headless",
                                  help="Progress lines instead of the live view."),
    json_file: Optional[str] = typer.Option(None, "--json", help="Write the summary JSON here."),
    run_dir: Optional[str] = typer.Option(
        None, "--run-dir", help="Run directory (default runs/<mission>-<YYYYmmdd-HHMMSS>)."),
    kill: list[str] = typer.Option([], "--kill", help="ROBOT@SECONDS: SIGKILL that robot's "
                                                      "process at a sim time (repeatable)."),
    fault: list[str] = typer.Option(
        [], "--fault", help="A disruption at a sim time (repeatable): freeze:ROBOT@T+D "
        "(SIGSTOP, SIGCONT D s later), restart:monitor@T, restart:router@T, flood:ROBOT@T+D "
        "(a rogue signing as ROBOT sends duplicate, stale, reordered, foreign-version and "
        "malformed messages)."),
    timeout: float = typer.Option(
        DEFAULT_TIMEOUT, "--timeout", help="Give up after S wall seconds (exit 1); 0: never."),
    router: Optional[str] = typer.Option(
        None, "--router", help="Use this router endpoint instead of starting one."),
    listen: Optional[str] = typer.Option(
        None, "--listen", help="The run's router also listens here (e.g. tcp/0.0.0.0:7447), "
        "so that outside tools can attach to the run (muster watch --connect, a foreign "
        "client) at a known address; not with --router."),
    ready_timeout: float = typer.Option(60.0, "--ready-timeout",
                                        help="Wall seconds for every process to come up."),
    stall_timeout: Optional[float] = typer.Option(
        None, "--stall-timeout", help="Sim seconds without any task started, advanced or "
        "achieved after which the run ends as stalled (exit 1), saying what is stuck and "
        "why; 0 never. Default: twice the longest time the robots take to give a stuck task "
        "up (docs/runtime.md)."),
    journal: bool = typer.Option(
        False, "--journal", help="Every agent records the events fed to its core in "
                                 "logs/<robot>.journal, to replay it offline."),
    agent_nice: int = typer.Option(
        5, "--agent-nice", help="Agents run this much below the router, world and monitor "
        "in CPU priority (0-19; 0 equal): with 30 agents on 2 cores the infrastructure they "
        "all depend on is served first (docs/runtime.md)."),
    secure: bool = typer.Option(
        False, "--secure", help="Per-process credentials (random passwords, 0600, in "
        "<run>/secure/) and the mission's generated ACL on the run's router: each process "
        "may put only under its own keys (deploy/README.md). Not with --router. A --fault "
        "flood's rogue connects as the robot it floods as; the router refuses its puts on "
        "the others' keys."),
    solve_seconds: float = typer.Option(DEFAULT_SOLVE_SECONDS, "--solve-seconds",
                                        help=SOLVE_SECONDS_HELP),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
) -> None:
    """Launch a mission locally: router, monitor, world and one agent process per robot.

    Waits until every process is up (liveliness), shows the live view (or progress lines with
    --headless), applies --kill at sim times, stops everything when the mission is achieved,
    on --timeout or Ctrl-C. Writes the run directory (pids.json, logs/, mission.toml,
    events.jsonl, summary.json). Exit 0 achieved, 1 not achieved, 2 bad input, 130 stopped
    by Ctrl-C. Example:

        muster up missions/warehouse.toml --robots 8 --speed 10 --kill r3@20
    """
    from .launcher import Launcher, UpRequest
    from .up_report import print_outcome

    with user_errors(verbose):
        name, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
        req = UpRequest(mission, robots=robots, strategy=name, strategy_options=options,
                        speed=speed, seed=seed,
                        headless=headless, json_file=json_file, run_dir=run_dir,
                        kills=tuple(kill), timeout=timeout or None, router=router,
                        ready_timeout=ready_timeout, journal=journal,
                        stall_timeout=stall_timeout, faults=tuple(fault), listen=listen,
                        agent_nice=agent_nice, secure=secure, solve_seconds=solve_seconds)
        outcome = Launcher(req).run()
    print_outcome(outcome)
    raise typer.Exit(outcome.exit_code)


def register(app: typer.Typer) -> None:
    app.command("up")(up)

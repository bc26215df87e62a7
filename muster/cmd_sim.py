"""`muster sim`: run a mission in process, deterministic, no Zenoh."""

from __future__ import annotations

from typing import Optional

import typer

from .errors import EXIT_NOT_ACHIEVED, EXIT_OK, user_errors
from .planned_schedule import DEFAULT_SOLVE_SECONDS, SOLVE_SECONDS_HELP
from .sim.run import SimRequest, print_summary, run_sim
from .strategy_cli import opt_option, opts_file_option, strategy_option
from .strategy_cli import resolve as resolve_strategy
from .timeouts import DEFAULT_SIM_TIMEOUT


def register(app: typer.Typer) -> None:
    @app.command("sim")
    def sim(
        mission: str = typer.Argument(..., help="Mission file (.toml) or PSPLIB instance (.sm)."),
        robots: Optional[int] = typer.Option(None, "--robots", "-n",
                                             help="Override the fleet size (r1..rN)."),
        strategy: str = strategy_option(),
        strategy_opt: list[str] = opt_option(),
        strategy_opts: Optional[str] = opts_file_option(),
        seed: int = typer.Option(0, "--seed", help="Random seed: one seed, one run."),
        kill: list[str] = typer.Option([], "--kill", help="ROBOT@SECONDS: kill a robot at a "
                                                          "sim time (repeatable)."),
        latency: float = typer.Option(0.0, "--latency", help="Message latency in seconds "
                                                             "(max of a uniform draw)."),
        loss: float = typer.Option(0.0, "--loss", help="Probability a message copy is lost."),
        duplicate: float = typer.Option(0.0, "--duplicate", help="Probability of a duplicate."),
        reorder: float = typer.Option(0.0, "--reorder", help="Probability of extra delay."),
        duration_noise: float = typer.Option(0.0, "--duration-noise",
                                             help="Actual durations = nominal x U(1-x, 1+x), "
                                                  "unknown to the robots."),
        travel_noise: float = typer.Option(0.0, "--travel-noise",
                                           help="Each robot drives at its speed x U(1-x, "
                                                "1+x), drawn once per robot, unknown to it."),
        timeout: float = typer.Option(
            DEFAULT_SIM_TIMEOUT, "--timeout", help="Give up after S sim seconds (exit 1): the "
            "simulated clock, so that a run stays deterministic."),
        max_time: Optional[float] = typer.Option(None, "--max-time", hidden=True,
                                                 help="The old name of --timeout."),
        solve_seconds: float = typer.Option(DEFAULT_SOLVE_SECONDS, "--solve-seconds",
                                            help=SOLVE_SECONDS_HELP),
        json_file: Optional[str] = typer.Option(None, "--json", help="Write the summary JSON."),
        run_dir: Optional[str] = typer.Option(None, "--run-dir",
                                              help="Where to write events.jsonl and summary "
                                                   "(default runs/sim-<mission>-<seed>-<time>)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary table."),
        verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
    ) -> None:
        """Simulate a mission with N decision cores in one process (no Zenoh).

        Example: muster sim missions/warehouse.toml --robots 8 --kill r3@20 --json out.json
        """
        with user_errors(verbose):
            name, options = resolve_strategy(strategy, strategy_opt, strategy_opts)
            req = SimRequest(mission=mission, robots=robots, strategy=name,
                             strategy_options=options, seed=seed, kills=tuple(kill),
                             latency=latency, loss=loss, duplicate=duplicate, reorder=reorder,
                             duration_noise=duration_noise, travel_noise=travel_noise,
                             max_time=timeout if max_time is None else max_time,
                             solve_seconds=solve_seconds, json_file=json_file,
                             run_dir=run_dir)
            result, out_dir = run_sim(req)
        if not quiet:
            print_summary(result, out_dir)
        raise typer.Exit(EXIT_OK if result.achieved else EXIT_NOT_ACHIEVED)

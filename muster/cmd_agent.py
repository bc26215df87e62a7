"""`muster agent`: run one robot (its decision core) as its own process over Zenoh."""

from __future__ import annotations

import logging
import os
import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors
from .inputs import check_strategy
from .strategy_cli import opt_option, refused, strategy_option
from .strategy_cli import resolve as resolve_strategy
from .zenoh_access import (ZenohAccess, access, base_config, config_option, password_file_option,
                           tls_ca_option, tls_cert_option, tls_key_option, user_option)

LISTENING = "AGENT_LISTENING"  # subscribed, token declared; waiting for the world's clock
READY = "AGENT_READY"  # core started (peers' snapshots merged), answering snapshot queries
DONE = "AGENT_DONE"
# A directory: the agent's loop runs under cProfile and leaves <dir>/<robot>.prof at exit (to
# find where an agent's CPU goes in a real run: its Python thread holds nearly all of it). The
# profile counts that thread's CPU time, not wall time: thirty agents on two cores spend most of
# their wall time runnable but waiting for a core, which a wall-clock profile charges to
# whatever function was preempted.
PROFILE_ENV = "MUSTER_PROFILE_DIR"


def agent(
    robot: str = typer.Option(..., "--id", help="This robot's id in the mission's fleet."),
    mission_file: Path = typer.Option(..., "--mission", "-m", help="Mission TOML file."),
    connect: Optional[list[str]] = typer.Option(
        None, "--connect", "-e", help="Router endpoint, e.g. tcp/127.0.0.1:7447 (repeatable; "
                                      "or the connect endpoints of --config)."),
    strategy: str = strategy_option(),
    strategy_opt: list[str] = opt_option(),
    seed: int = typer.Option(0, "--seed", help="Seeds the strategy's random source (with "
                                               "the robot's id)."),
    robots: Optional[int] = typer.Option(
        None, "--robots", help="Resize the fleet to N robots (as the world's --robots)."),
    world_timeout: float = typer.Option(
        60.0, "--world-timeout", help="Wall seconds to wait for the world's first state."),
    log_file: Optional[Path] = typer.Option(None, "--log", help="Append this robot's log here."),
    journal: Optional[Path] = typer.Option(
        None, "--journal", help="Append every batch of events fed to the core here, to replay "
                                "it offline (agent.journal)."),
    nice: int = typer.Option(
        0, "--nice", help="Lower this process's CPU priority by N (0-19) at start, so that "
                          "the router, world and monitor are not starved when many agents "
                          "share the cores (muster up passes its --agent-nice)."),
    config: Optional[Path] = config_option(),
    user: Optional[str] = user_option(),
    password_file: Optional[Path] = password_file_option(),
    tls_ca: Optional[Path] = tls_ca_option(),
    tls_cert: Optional[Path] = tls_cert_option(),
    tls_key: Optional[Path] = tls_key_option(),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Info logs; tracebacks."),
) -> None:
    """Run one robot: its decision core fed from the bus, its body driven through cmd/<id>.

    Declares its liveliness token once subscribed (AGENT_LISTENING), starts its core at the
    world's first state and prints AGENT_READY; exits 0 on SIGTERM or Ctrl-C. Exit 2 for bad
    input (unknown robot, bad mission, no router, no world within --world-timeout). Example:

        muster agent --id r1 --mission missions/smoke.toml --connect tcp/127.0.0.1:7447
    """
    with user_errors(verbose):
        if not world_timeout > 0:
            raise UsageError(f"--world-timeout must be > 0, got {world_timeout}")
        if not 0 <= nice <= 19:
            raise UsageError(f"--nice must be within 0..19, got {nice}")
        if nice:
            os.nice(nice)
        name, options = resolve_strategy(strategy, strategy_opt)
        run_agent(robot, mission_file, connect, strategy=name, options=options, seed=seed,
                  robots=robots,
                  world_timeout=world_timeout, log_file=log_file, journal=journal,
                  verbose=verbose,
                  access=access(config, user, password_file, tls_ca, tls_cert, tls_key))


def run_agent(robot: str, mission_file: Path, connect: list[str], *, strategy: str = "dptss",
              options: object = None, seed: int = 0,
              robots: int | None = None, world_timeout: float = 60.0,
              log_file: Path | None = None, journal: Path | None = None,
              verbose: bool = False,
              access: ZenohAccess = ZenohAccess()) -> None:
    """Load, connect, run until SIGTERM/SIGINT. Raises UsageError / MissionError."""
    from agent.core import DecisionCore
    from agent.journal import JournalWriter
    from agent.runtime import AgentRuntime, NoWorld, RuntimeConfig
    from protocol.bus import BusError
    from protocol.zenoh_bus import ZenohBus
    from protocol.zenoh_config import use_one_worker_runtime

    from .inputs import load_any

    _setup_logging(robot, log_file, verbose)
    mission = load_any(str(mission_file), robots)
    if robot not in mission.robot_by_id:
        known = ", ".join(r.id for r in mission.robots[:12])
        more = ", ..." if len(mission.robots) > 12 else ""
        raise UsageError(f"--id {robot!r}: no such robot in mission {mission.id!r} "
                         f"({known}{more}); use --robots N to resize the fleet")
    check_strategy(strategy)
    with refused(strategy):
        core = DecisionCore(mission, robot, strategy, options=options, seed=seed)
    # Thirty agents on two cores: zenoh's six worker threads per agent were a quarter of its
    # CPU, for one link (docs/zenoh.md, "Threads").
    use_one_worker_runtime()
    try:
        bus = ZenohBus(robot, mission.id, connect or [], base=base_config(access))
    except BusError as exc:
        raise UsageError(str(exc)) from None
    writer = JournalWriter(journal) if journal is not None else None
    rt = AgentRuntime(core, bus, RuntimeConfig(world_timeout=world_timeout), journal=writer)
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: rt.stop())
    try:
        rt.setup()
        _say(f"{LISTENING} {robot}")
        if rt.wait_world():
            rt.start()
            _say(f"{READY} {robot}")
            logging.getLogger("muster.agent").info("%s: started at sim %.3f (%s)", robot,
                                                   rt.now(), strategy)
            _run_profiled(rt, robot) if os.environ.get(PROFILE_ENV) else rt.run()
    except NoWorld as exc:
        raise UsageError(str(exc)) from None
    finally:
        bus.close()
        if writer is not None:
            writer.close()
    fed = ", ".join(f"{k} {v}" for k, v in sorted(rt.fed.items()))
    _say(f"{DONE} {robot} t={rt.now():.2f} published={sum(bus.stats.published.values())} "
         f"received={sum(bus.stats.received.values())} rejected="
         f"{sum(bus.stats.rejected.values())} events: {fed}")


def _run_profiled(rt, robot: str) -> None:
    import cProfile
    import time

    out = Path(os.environ[PROFILE_ENV])
    out.mkdir(parents=True, exist_ok=True)
    prof = cProfile.Profile(time.thread_time)
    try:
        prof.runcall(rt.run)
    finally:
        prof.dump_stats(str(out / f"{robot}.prof"))


def _setup_logging(robot: str, log_file: Path | None, verbose: bool) -> None:
    level = logging.INFO if verbose else logging.WARNING
    fmt = f"%(asctime)s agent {robot}: %(message)s"
    if log_file is not None:
        log_file.parent.mkdir(parents=True, exist_ok=True)
        logging.basicConfig(level=level, filename=str(log_file), format=fmt)
    else:
        logging.basicConfig(level=level, stream=sys.stderr, format=fmt)


def _say(line: str) -> None:
    """A status line on stdout; a reader that went away (launcher gone) is not our failure."""
    try:
        print(line, flush=True)
    except BrokenPipeError:
        pass


def register(app: typer.Typer) -> None:
    app.command("agent")(agent)

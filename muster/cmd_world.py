"""`muster world`: run the world process (pymunk physics) for one mission over Zenoh."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from .errors import UsageError, user_errors
from .zenoh_access import (ZenohAccess, access, base_config, config_option, password_file_option,
                           tls_ca_option, tls_cert_option, tls_key_option, user_option)


def parse_scales(items: list[str]) -> dict[str, float]:
    """TASK=FACTOR pairs (for --duration-scale) -> {task: factor}; UsageError when malformed."""
    out: dict[str, float] = {}
    for it in items:
        task, sep, val = it.partition("=")
        try:
            factor = float(val)
        except ValueError:
            factor = -1.0
        if not sep or not task or not factor > 0.0:
            raise UsageError(f"--duration-scale {it!r}: expected TASK=FACTOR with FACTOR > 0")
        out[task] = factor
    return out


def world(
    mission_file: Path = typer.Argument(..., help="Mission TOML file."),
    connect: Optional[list[str]] = typer.Option(
        None, "--connect", "-e", help="Router endpoint, e.g. tcp/127.0.0.1:7447 (repeatable; "
                                      "or the connect endpoints of --config)."),
    speed: float = typer.Option(1.0, "--speed", help="Sim seconds per wall second."),
    seed: int = typer.Option(0, "--seed", help="Seed for every random choice of the world."),
    robots: Optional[int] = typer.Option(
        None, "--robots", help="Resize the fleet to N robots (as `muster up --robots`)."),
    snapshot_every: float = typer.Option(
        0.0, "--snapshot-every", help="Write a PNG frame every S sim seconds (needs --out)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for PNG frames."),
    duration_scale: Optional[list[str]] = typer.Option(
        None, "--duration-scale",
        help="TASK=FACTOR: scale that dwell task's duration (repeatable)."),
    config: Optional[Path] = config_option(),
    user: Optional[str] = user_option(),
    password_file: Optional[Path] = password_file_option(),
    tls_ca: Optional[Path] = tls_ca_option(),
    tls_cert: Optional[Path] = tls_cert_option(),
    tls_key: Optional[Path] = tls_key_option(),
    verbose: bool = typer.Option(False, "--verbose", "-v",
                                 help="Log refused commands; tracebacks."),
) -> None:
    """Simulate the mission's physics and publish world/state and task events.

    Prints WORLD_READY once it listens for commands; stops cleanly (exit 0) on SIGTERM or
    Ctrl-C. Example:

        muster world missions/warehouse.toml --connect tcp/127.0.0.1:7447 --speed 10
    """
    with user_errors(verbose):
        if not speed > 0.0:
            raise UsageError(f"--speed must be > 0, got {speed}")
        if snapshot_every < 0.0 or (snapshot_every > 0.0 and out is None):
            raise UsageError("--snapshot-every S needs S >= 0 and --out DIR")
        scales = parse_scales(duration_scale or [])
        run_world(mission_file, connect, speed=speed, seed=seed, robots=robots,
                  snapshot_every=snapshot_every, out=out, duration_scale=scales, verbose=verbose,
                  access=access(config, user, password_file, tls_ca, tls_cert, tls_key))


def run_world(mission_file: Path, connect: list[str], *, speed: float = 1.0, seed: int = 0,
              robots: int | None = None, snapshot_every: float = 0.0, out: Path | None = None,
              duration_scale: dict[str, float] | None = None, verbose: bool = False,
              access: ZenohAccess = ZenohAccess()) -> None:
    """Load the mission, connect, run until SIGTERM/SIGINT. Raises UsageError / MissionError."""
    import logging

    from missions.loader import load_mission
    from protocol.bus import BusError
    from protocol.keys import WORLD_NODE
    from protocol.zenoh_bus import ZenohBus
    from world.runtime import WorldRuntime
    from world.sim import WorldSim

    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, stream=sys.stderr,
                        format="world: %(message)s")
    mission = load_mission(mission_file)
    if robots is not None:
        from missions.fleet import with_fleet_size
        mission = with_fleet_size(mission, robots)
    unknown = sorted(set(duration_scale or {}) - set(mission.task_by_id))
    if unknown:
        raise UsageError(f"--duration-scale: unknown task(s) {', '.join(unknown)}")
    sim = WorldSim(mission, seed=seed, duration_scale=duration_scale, speed=speed)
    frames = None
    if snapshot_every > 0.0 and out is not None:
        from world.render import FrameWriter
        frames = FrameWriter(mission, out)
    try:
        bus = ZenohBus(WORLD_NODE, mission.id, connect or [], base=base_config(access))
    except BusError as exc:
        raise UsageError(str(exc)) from None
    rt = WorldRuntime(sim, bus, speed=speed, frame_every=snapshot_every, on_frame=frames)
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: rt.stop())
    try:
        rt.setup()
        print("WORLD_READY", mission.id, len(mission.robots), flush=True)
        rt.run()
    finally:
        bus.close()
    s = rt.stats
    print(f"WORLD_DONE t={sim.time:.2f} commands={s.commands} refused={s.refused} "
          f"held={s.held} events={s.events} states={s.states}", flush=True)


def register(app: typer.Typer) -> None:
    app.command("world")(world)

"""The `muster` command: one typer app, one module per command group (muster/cmd_*.py).

Each command is a thin parser around a plain function; errors for people become exit code 2 with
a message on stderr (muster.errors), never a traceback unless --verbose.
"""

from __future__ import annotations

import faulthandler
import importlib
import inspect
import signal
import sys
from typing import Any

import typer

from .help_format import show_flags_bare

HELP = "Decentralized runtime for teams of heterogeneous robots (DPTSS over Zenoh)."
# Command name -> the module that registers it, in --help order. A process started for one
# command imports that module alone: every robot is a `muster agent` process, and importing the
# bench, mission and report modules too cost each of them a quarter second of CPU at start-up.
COMMANDS: dict[str, str] = {
    "up": "cmd_up", "watch": "cmd_watch", "status": "cmd_watch", "ps": "cmd_ps",
    "logs": "cmd_ps", "kill": "cmd_kill", "revive": "cmd_kill", "report": "cmd_report",
    "sim": "cmd_sim", "solve": "cmd_solve", "mission": "cmd_mission", "bench": "cmd_bench",
    "deploy": "cmd_deploy", "router": "cmd_router",
    "world": "cmd_world", "agent": "cmd_agent", "monitor": "cmd_monitor",
}
# The processes `muster up` starts; run by hand only to spread a run over hosts. Listed apart,
# after what people type.
INTERNAL = ("router", "world", "agent", "monitor")
INTERNAL_PANEL = "One process of a run (started by `muster up`; by hand across hosts)"


def build(command: str | None = None) -> typer.Typer:
    """The `muster` app with every command, or only the module that registers `command`."""
    app = typer.Typer(name="muster", help=HELP, no_args_is_help=True, add_completion=False,
                      pretty_exceptions_enable=False)

    @app.callback()
    def _group(
        show_version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                      help="Print muster's version and exit."),
    ) -> None:
        # (a group even when one command is registered: `muster agent ...` keeps its name)
        pass

    show_flags_bare()
    modules = [COMMANDS[command]] if command in COMMANDS else list(dict.fromkeys(
        COMMANDS.values()))
    for name in modules:
        importlib.import_module(f"{__package__}.{name}").register(app)
    _arrange(app)
    return app


def _arrange(app: typer.Typer) -> None:
    """Commands in COMMANDS' order (a module registers several), the internal ones apart."""
    rank = {name: i for i, name in enumerate(COMMANDS)}
    app.registered_commands.sort(key=lambda c: rank.get(c.name or "", len(rank)))
    app.registered_groups.sort(key=lambda g: rank.get(g.name or "", len(rank)))
    for info in (*app.registered_commands, *app.registered_groups):
        if info.name in INTERNAL:
            info.rich_help_panel = INTERNAL_PANEL
    for cmd in app.registered_commands:
        doc = inspect.getdoc(cmd.callback) if cmd.callback else None
        if doc and not cmd.short_help:
            # The list shows a docstring's first paragraph with its line breaks kept (rich
            # markup): a sentence wrapped in the source came out broken in three lines.
            cmd.short_help = " ".join(doc.split("\n\n")[0].split())


def version_line() -> str:
    """`muster X (Python Y, eclipse-zenoh Z)`, from the installed metadata (no import)."""
    from importlib.metadata import PackageNotFoundError, version

    def of(dist: str) -> str:
        try:
            return version(dist)
        except PackageNotFoundError:
            return "not installed"

    return (f"muster {of('muster')} (Python {sys.version.split()[0]}, "
            f"eclipse-zenoh {of('eclipse-zenoh')})")


def _version(value: bool) -> None:
    if value:
        print(version_line())
        raise typer.Exit(0)


def command_of(argv: list[str]) -> str | None:
    """The command an argument list names (its first word), or None (`--help`, nothing)."""
    for arg in argv:
        if arg.startswith("-"):
            return None  # an option before any command: only --help exists there
        return arg
    return None


def __getattr__(name: str) -> Any:
    if name == "app":  # the whole app, for tests and tools that drive it in-process
        globals()["app"] = built = build()
        return built
    raise AttributeError(name)


SWITCH_INTERVAL = 0.0005  # s: how long a running thread keeps the GIL from a waiting one


def main() -> None:
    # `kill -USR1 PID` prints every thread's Python stack to stderr (the process's log in a
    # run): the one way to see where a process that does not exit is stuck.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    # Received messages and liveliness changes reach the loop through pump threads
    # (protocol.zenoh_receive), which wait for the GIL; with the default 5 ms switch interval a
    # busy main thread (a core planning) holds each off up to 5 ms per sample. It only costs
    # when a thread is waiting (a round trip through a router with the receiver doing CPU work:
    # 5.2 ms at 5 ms, 0.76 ms at 0.5 ms; docs/zenoh.md §6).
    sys.setswitchinterval(SWITCH_INTERVAL)
    build(command_of(sys.argv[1:]))()

"""`muster --help` and `--version`: what people type comes first, flags read as flags, and the
version is the installed one."""

from __future__ import annotations

from importlib.metadata import version

import typer.main
from typer.testing import CliRunner

from muster import cli


def _paths(cmd, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command and subcommand of the app, as the words that name it."""
    out = [prefix]
    for name, sub in getattr(cmd, "commands", {}).items():
        out += _paths(sub, (*prefix, name))
    return out


def _help(*words: str) -> str:
    done = CliRunner().invoke(cli.build(), [*words, "--help"])
    assert done.exit_code == 0, done.output
    return done.output


def test_no_help_shows_a_value_placeholder_for_a_flag() -> None:
    paths = _paths(typer.main.get_command(cli.build()))
    assert len(paths) > len(cli.COMMANDS)  # (bench and mission subcommands too)
    shown = {" ".join(p) or "muster": _help(*p) for p in paths}
    assert [name for name, text in shown.items() if "<bool>" in text] == []
    headless = next(line for line in shown["up"].splitlines() if "--headless" in line
                    and "Progress" in line)
    assert "<" not in headless  # a flag, and options with values still show their type:
    assert any("--speed" in line and "<float>" in line for line in shown["up"].splitlines())


def test_user_commands_come_before_the_processes_of_a_run() -> None:
    text = _help()
    first = [line.split()[1] for line in text.splitlines()
             if line.startswith("│ ") and len(line.split()) > 2 and line.split()[1] in
             cli.COMMANDS]
    assert first[:3] == ["up", "watch", "status"]
    internal = text.index(cli.INTERNAL_PANEL[:20])
    assert all(text.index(f"│ {name} ") > internal for name in cli.INTERNAL)
    assert all(text.index(f"│ {name} ") < internal for name in ("report", "sim", "bench"))


def test_version_is_the_installed_one_and_exits_0() -> None:
    done = CliRunner().invoke(cli.build(), ["--version"])
    assert done.exit_code == 0
    assert done.output.startswith(f"muster {version('muster')} (Python 3.")
    assert "eclipse-zenoh" in done.output

"""The CLI builds only the command a process runs (muster.cli.build), and the map from command
names to modules stays true to what the modules register."""

from __future__ import annotations

import typer.main

from muster import cli


def _names(app) -> set[str]:
    return set(typer.main.get_command(app).commands)


def test_every_command_is_registered_by_the_module_the_map_names() -> None:
    for name, module in cli.COMMANDS.items():
        got = _names(cli.build(name))
        assert name in got, f"{module} does not register {name!r}"
        assert got <= {n for n, m in cli.COMMANDS.items() if m == module}


def test_the_whole_app_has_every_command_and_nothing_the_map_lacks() -> None:
    assert _names(cli.build()) == set(cli.COMMANDS)
    assert _names(cli.app) == set(cli.COMMANDS)


def test_the_command_is_the_first_word_unless_an_option_comes_first() -> None:
    assert cli.command_of(["agent", "--id", "r1"]) == "agent"
    assert cli.command_of(["--help"]) is None
    assert cli.command_of([]) is None
    assert cli.command_of(["nosuch"]) == "nosuch"
    assert cli.build("nosuch") is not None and _names(cli.build("nosuch")) == set(cli.COMMANDS)

"""--strategy, --strategy-opt and --strategy-opts: choices and help from the registry, errors
as exit 2, and the options passed on to each robot's process unchanged."""

from __future__ import annotations

from typer.testing import CliRunner

from agent import strategies
from muster import cli
from muster.strategy_cli import argv, resolve


def test_the_help_lists_every_registered_strategy_with_its_summary():
    out = CliRunner().invoke(cli.build("sim"), ["sim", "--help"])
    text = " ".join(out.output.replace("│", " ").split())
    for name in strategies.names():
        assert f"{name}:" in text
    assert "Dynamic Priority-based Task Selection" in text and "--strategy-opt" in text


def test_bad_strategies_and_options_are_exit_2_with_the_reason(tmp_path):
    run = CliRunner().invoke
    app = cli.build("sim")
    out = run(app, ["sim", "missions/smoke.toml", "--strategy", "nope"])
    assert out.exit_code == 2 and "unknown strategy 'nope'" in out.output
    out = run(app, ["sim", "missions/smoke.toml", "--strategy-opt", "initial_passes=lots"])
    assert out.exit_code == 2 and "initial_passes='lots': expected int" in out.output
    out = run(app, ["sim", "missions/smoke.toml", "--strategy-opt", "novalue"])
    assert out.exit_code == 2 and "expected KEY=VALUE" in out.output
    bad = tmp_path / "o.toml"
    bad.write_text("[dptss\n")
    out = run(app, ["sim", "missions/smoke.toml", "--strategy-opts", str(bad)])
    assert out.exit_code == 2 and "not TOML" in out.output


def test_a_robot_process_gets_the_same_options():
    name, opts = resolve("dptss", ["repair_passes=3"])
    args = argv(name, opts)
    assert args == ["--strategy", "dptss", "--strategy-opt", "repair_passes=3"]
    again = resolve(args[1], [args[3]])
    assert again == (name, opts)
    assert argv(*resolve("greedy")) == ["--strategy", "greedy"]

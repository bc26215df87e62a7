"""`UpRequest` and `SimRequest` take their options by name, and the commands hand each option to
the field of its name (by position, a dozen options in a row were easily misread)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

import muster.cmd_sim
from muster import cli
from muster.errors import UsageError
from muster.launcher import UpRequest
from muster.sim.run import SimRequest
from tests.helpers.procs import REPO

WAREHOUSE = str(REPO / "missions" / "warehouse.toml")


@pytest.mark.parametrize("request_type", [UpRequest, SimRequest])
def test_options_are_given_by_name_only(request_type) -> None:
    assert request_type("m.toml", robots=3).robots == 3
    with pytest.raises(TypeError):
        request_type("m.toml", 3)


def test_sim_hands_every_option_to_its_field(monkeypatch) -> None:
    seen: list[SimRequest] = []

    def record(req: SimRequest):
        seen.append(req)
        raise UsageError("recorded")

    monkeypatch.setattr(muster.cmd_sim, "run_sim", record)
    args = ["sim", WAREHOUSE, "--robots", "5", "--strategy", "greedy", "--seed", "7",
            "--kill", "r2@3", "--latency", "0.01", "--loss", "0.02", "--duplicate", "0.03",
            "--reorder", "0.04", "--duration-noise", "0.05", "--timeout", "99",
            "--json", "out.json", "--run-dir", "rd"]
    done = CliRunner().invoke(cli.build("sim"), args)
    assert done.exit_code == 2 and "recorded" in done.output, done.output
    from agent.strategies import NoOptions

    assert seen == [SimRequest(WAREHOUSE, robots=5, strategy="greedy",
                               strategy_options=NoOptions(), seed=7, kills=("r2@3",),
                               latency=0.01, loss=0.02, duplicate=0.03, reorder=0.04,
                               duration_noise=0.05, max_time=99.0, json_file="out.json",
                               run_dir="rd")]

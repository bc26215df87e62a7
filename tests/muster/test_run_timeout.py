"""One name for the run timeout: `--timeout S`, wall seconds for `muster up` (default an hour,
0 never), sim seconds for `muster sim` (its old `--max-time` still works, unlisted)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

import muster.launcher
from muster import cli
from muster.errors import UsageError
from muster.launcher import UpRequest
from muster.timeouts import DEFAULT_TIMEOUT
from tests.helpers.procs import REPO

WAREHOUSE = str(REPO / "missions" / "warehouse.toml")  # 8 robots: achieved at sim t=50


def _up_request(monkeypatch, *args: str) -> UpRequest:
    """The request `muster up ARGS` hands the launcher (which then stops there)."""
    seen: list[UpRequest] = []

    class Recorder:
        def __init__(self, req: UpRequest) -> None:
            seen.append(req)
            raise UsageError("recorded")

    monkeypatch.setattr(muster.launcher, "Launcher", Recorder)
    done = CliRunner().invoke(cli.build("up"), ["up", WAREHOUSE, *args])
    assert done.exit_code == 2 and "recorded" in done.output, done.output
    return seen[0]


def test_up_has_a_default_timeout_and_0_means_never(monkeypatch) -> None:
    assert DEFAULT_TIMEOUT == UpRequest("x").timeout == 3600.0
    assert _up_request(monkeypatch).timeout == DEFAULT_TIMEOUT
    assert _up_request(monkeypatch, "--timeout", "90").timeout == 90.0
    assert _up_request(monkeypatch, "--timeout", "0").timeout is None


@pytest.mark.parametrize("args, code", [([], 0), (["--timeout", "20"], 1),
                                        (["--max-time", "20"], 1)])
def test_sim_timeout_is_in_sim_seconds(tmp_path, args, code) -> None:
    done = CliRunner().invoke(cli.build("sim"), ["sim", WAREHOUSE, "--robots", "8", "-q",
                                                 "--run-dir", str(tmp_path / "run"), *args])
    assert done.exit_code == code, done.output


def test_sim_refuses_a_timeout_that_is_not_positive_and_hides_the_old_name() -> None:
    done = CliRunner().invoke(cli.build("sim"), ["sim", WAREHOUSE, "--timeout", "0"])
    assert done.exit_code == 2 and "--timeout 0: expected sim seconds > 0" in done.output
    text = CliRunner().invoke(cli.build("sim"), ["sim", "--help"]).output
    assert "--timeout" in text and "--max-time" not in text

"""The operator's tools find a secured run's credentials in its run directory
(muster.secure_run.operator_access), and offer them only to that run's router."""

from __future__ import annotations

from pathlib import Path

from muster.cmd_watch import resolve_target
from muster.secure_run import SecureRun, operator_access
from muster.zenoh_access import ZenohAccess
from tests.muster.fake_runs import dead_pid, write_run

RUN_ROUTER = "tcp/127.0.0.1:9"


def secured(run: Path) -> Path:
    write_run(run, launcher_pid=dead_pid(), router=RUN_ROUTER)
    SecureRun(run, "smoke", ["r1", "r2", "r3"])
    return run


def test_a_secured_run_lends_the_operator_password_and_a_plain_one_nothing(tmp_path) -> None:
    run = secured(tmp_path / "runs" / "smoke-1")
    acc = operator_access(run)
    assert acc.user == "operator" and acc.password_file == run / "secure" / "operator.password"
    assert acc.password_file.read_text().strip()  # the password muster up generated
    plain = write_run(tmp_path / "runs" / "smoke-0", launcher_pid=dead_pid())
    assert operator_access(plain) == ZenohAccess()


def test_watch_and_status_offer_the_credentials_only_to_the_run_s_router(tmp_path) -> None:
    root = tmp_path / "runs"
    run = secured(root / "smoke-1")
    mine = operator_access(run)
    # The run's router, reached by its endpoint or by naming the run directory.
    assert resolve_target(RUN_ROUTER, None, root=root).access == mine
    assert resolve_target("tcp/127.0.0.1:10", None, str(run), root=root).access == mine
    assert resolve_target("tcp/127.0.0.1:10", "smoke", str(run), root=root).access == mine
    # Another router, the latest run not named: no password of that run goes there.
    assert resolve_target("tcp/127.0.0.1:10", None, root=root).access == ZenohAccess()
    assert resolve_target("tcp/127.0.0.1:10", "smoke", root=root).access == ZenohAccess()

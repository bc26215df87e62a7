"""`make demo` stopped with Ctrl-C ends without make's error line: `muster up` exits 130 when
a signal stops it (128 + SIGINT), and the recipe takes that for a normal end. The recipe runs
here with a stand-in for `muster up` that exits as the launcher does."""

from __future__ import annotations

import re
import shutil
import signal
import sys
from pathlib import Path

import pytest

from muster.launcher import UpOutcome
from tests.helpers.procs import REPO

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="no make here")


def test_up_exits_128_plus_the_signal_that_stopped_it() -> None:
    def outcome(achieved: bool, sig: int | None) -> int:
        return UpOutcome(achieved, "", {}, Path("."), sig).exit_code
    assert outcome(False, signal.SIGINT) == 130 and outcome(False, signal.SIGTERM) == 143
    assert outcome(False, None) == 1 and outcome(True, signal.SIGINT) == 0


def _fake_bin(where: Path, code: int) -> Path:
    """A `muster` that says it runs, waits for SIGINT and exits `code`; a `python` beside it
    (the recipe's prerequisite, never run)."""
    where.mkdir()
    (where / "muster").write_text(
        f"#!{sys.executable}\nimport signal, sys\n"
        # (blocked before it says it runs, so a SIGINT right after is waited for, not lost)
        "signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})\n"
        "print('UP', *sys.argv[1:3], flush=True)\nsignal.sigwait({signal.SIGINT})\n"
        f"sys.exit({code})\n")
    (where / "muster").chmod(0o755)
    (where / "python").write_text("")
    return where


@pytest.mark.parametrize("code, clean", [(130, True), (1, False)])
def test_ctrl_c_of_make_demo_leaves_no_error_line(procs, tmp_path, code, clean) -> None:
    fake = _fake_bin(tmp_path / "bin", code)
    stamp = tmp_path / "stamp"  # newer than pyproject.toml: nothing to install
    stamp.touch()
    make = procs.spawn(["make", "-s", "demo", f"BIN={fake}", f"STAMP={stamp}"], cwd=REPO)
    make.wait_for(r"^UP up missions/warehouse.toml")
    make.signal(signal.SIGINT)  # to the whole process group, as a terminal's Ctrl-C
    make.wait(10)
    # (under `make test` the recipe's make is a sub-make: "make[1]: ***")
    assert (re.search(r"make(\[\d+\])?: \*\*\*", make.output()) is None) == clean, \
        make.output()

"""A stopping router ends even when its session's close hangs with the GIL held."""

from __future__ import annotations

import subprocess
import sys

from tests.helpers.procs import REPO

# The child arms the exit, then holds the GIL for ever inside one C call (sum over an endless
# iterator never returns to the eval loop), as a close that hangs inside zenoh can.
HOLD_GIL = """
import itertools
from muster.cmd_router import arm_exit
arm_exit(grace=0.2, alarm_after=1)
sum(itertools.repeat(1))
"""


def test_a_process_that_holds_the_gil_still_ends_after_arm_exit() -> None:
    child = subprocess.Popen([sys.executable, "-c", HOLD_GIL], cwd=REPO, start_new_session=True)
    try:
        code = child.wait(timeout=20)  # the old thread-only exit never came back
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert code in (0, -14)  # the thread's os._exit(0) or the kernel's SIGALRM

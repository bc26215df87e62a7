"""Fixtures shared by every test directory.

- `procs`: a `tests.helpers.procs.ProcessGroup`; every child it spawned is stopped (SIGTERM, then
  SIGKILL, by process group) when the test ends, and the test fails if any process it started
  (or any descendant of those) is still running afterwards.
- `router`: the endpoint (`tcp/127.0.0.1:<free port>`) of a fresh `muster router` child.
- `router_proc`: the same router as a `RouterProc` (endpoint, zid, child) for tests that stop it.

The whole run is capped at MEMORY_CAP of address space (children inherit it).
"""

from __future__ import annotations

import resource
from collections.abc import Iterator

import pytest

from tests.helpers.procs import ProcessGroup, RouterProc, start_router

# A runaway test should fail alone, with a MemoryError that names it, rather than have the
# kernel's OOM killer end the whole run (one CI run died at 24 GiB, the test unknown). The
# suite peaks near 300 MB of RSS; a muster child maps about 1 GB (zenoh's threads).
MEMORY_CAP = 8 << 30


def pytest_configure(config: pytest.Config) -> None:
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = MEMORY_CAP if hard == resource.RLIM_INFINITY else min(MEMORY_CAP, hard)
    if soft == resource.RLIM_INFINITY or soft > cap:
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


@pytest.fixture
def procs() -> Iterator[ProcessGroup]:
    group = ProcessGroup()
    yield group
    leftovers = group.stop_all()
    assert not leftovers, "processes left running after the test (killed now):\n" + "\n".join(
        leftovers)


@pytest.fixture
def router_proc(procs: ProcessGroup) -> RouterProc:
    return start_router(procs)


@pytest.fixture
def router(router_proc: RouterProc) -> str:
    return router_proc.endpoint

"""Fixtures shared by every test directory.

- `procs`: a `tests.helpers.procs.ProcessGroup`; every child it spawned is stopped (SIGTERM, then
  SIGKILL, by process group) when the test ends, and the test fails if any process it started
  (or any descendant of those) is still running afterwards.
- `router`: the endpoint (`tcp/127.0.0.1:<free port>`) of a fresh `muster router` child.
- `router_proc`: the same router as a `RouterProc` (endpoint, zid, child) for tests that stop it.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.helpers.procs import ProcessGroup, RouterProc, start_router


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

"""`muster bench rtt` end to end, with few rounds (the figures themselves are not checked)."""

from __future__ import annotations

import json

import pytest

from tests.helpers.procs import free_port

pytestmark = pytest.mark.zenoh

KEYS = {"count", "median_us", "p90_us", "p99_us", "max_us"}


def test_bench_rtt_starts_its_own_router_and_cleans_up(procs, tmp_path):
    out = tmp_path / "rtt.json"
    child = procs.python("-m", "muster", "bench", "rtt", "--count", "30", "--warmup", "5",
                         "--json", str(out))
    assert child.wait(60) == 0, child.output()
    result = json.loads(out.read_text())
    assert KEYS <= set(result) and result["count"] == 30
    assert 0 < result["median_us"] <= result["p90_us"] <= result["p99_us"] <= result["max_us"]
    assert "median" in child.output()
    # procs' teardown fails the test if the router or pong outlived the bench.


def test_bench_rtt_uses_a_given_router(procs, router):
    child = procs.python("-m", "muster", "bench", "rtt", "--connect", router, "--count", "10",
                         "--warmup", "0")
    assert child.wait(60) == 0, child.output()
    assert router in child.output()


def test_bench_rtt_reports_an_unreachable_router(procs):
    child = procs.python("-m", "muster", "bench", "rtt", "--connect",
                         f"tcp/127.0.0.1:{free_port()}", "--count", "10")
    assert child.wait(60) == 2
    assert "muster: error:" in child.output() and "Traceback" not in child.output()

"""The long benchmarks say how long they will take before they start (muster.bench_eta)."""

from __future__ import annotations

import os

import pytest
from typer.testing import CliRunner

import muster.bench_failover
import muster.bench_quality
import muster.bench_scale
from muster import cli
from muster.bench_eta import failover_minutes, quality_minutes, scale_minutes, up_run_minutes
from muster.errors import UsageError


def test_the_estimates_give_back_what_was_measured() -> None:
    assert quality_minutes(480, 30, jobs=2, cores=2) == pytest.approx(21.0)
    assert quality_minutes(480, 30, jobs=8, cores=2) == pytest.approx(21.0)  # 2 cores
    assert quality_minutes(480, 30, jobs=1, cores=2) == pytest.approx(42.0)
    assert quality_minutes(480, 60, jobs=2, cores=2) > 2 * 21.0  # larger instances cost more
    assert [up_run_minutes(n) for n in (10, 30, 50, 100)] == [1.0, 1.0, 3.0, 11.0]
    assert up_run_minutes(40) == pytest.approx(2.0) and up_run_minutes(200) == 44.0
    assert scale_minutes([10, 30], speed=5.0) == 2.0 and scale_minutes([50], 10.0) == 1.5
    assert failover_minutes(8, runs=10, speed=5.0) == 10.0


def _stop(*_, **__):
    raise UsageError("benchmark would start here")


@pytest.mark.parametrize("args, target, line", [
    (["bench", "quality", "--suite", "j30", "--jobs", "2"], (muster.bench_quality, "run_suite"),
     "expected duration: about {q} min (480 instances of 30 activities on {w} worker"),
    (["bench", "scale", "--robots", "10,30,100"], (muster.bench_scale, "measure"),
     "expected duration: about 13 min (10 robots ~1 min, 30 robots ~1 min, 100 robots ~11 min;"),
    (["bench", "failover", "--robots", "8", "--runs", "3"], (muster.bench_failover, "one_run"),
     "expected duration: about 3 min (3 runs of 8 robots at --speed 5, ~1 min each;"),
])
def test_a_long_benchmark_prints_its_duration_before_it_starts(monkeypatch, args, target,
                                                                line) -> None:
    monkeypatch.setattr(*target, _stop)
    done = CliRunner().invoke(cli.build("bench"), args)
    workers = min(2, os.cpu_count() or 1)
    line = line.format(q=round(quality_minutes(480, 30, 2)), w=workers)
    assert done.exit_code == 2, done.output
    first, rest = done.output.split("\n", 1)
    assert first.startswith(line) and first.endswith(" on 2 cores)"), done.output  # one line
    assert "benchmark would start here" in rest

"""`muster bench bus` runs and reports what it measured (the figures are not checked)."""

from __future__ import annotations

import json
import subprocess
import sys

from muster.bench_bus import run_bus_bench
from tests.helpers.procs import REPO


def test_bus_bench_counts_every_delivery():
    result = run_bus_bench(messages=300, receivers=3, faults=False)
    assert result.delivered == 900 and result.publishes_per_s > 0


def test_bus_bench_with_faults_loses_some():
    result = run_bus_bench(messages=2000, receivers=2, faults=True)
    assert 0 < result.delivered < 4000 * 1.05


def test_bench_bus_command_writes_json(tmp_path):
    out = tmp_path / "bus.json"
    done = subprocess.run([sys.executable, "-m", "muster", "bench", "bus", "--messages", "500",
                           "--receivers", "2", "--json", str(out)], cwd=REPO,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["delivered"] == 1000
    assert "deliveries/s" in done.stdout

"""`muster world` input errors and `muster bench world` output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from muster.cli import app

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("args, msg", [
    (("missing.toml",), "no such file"),
    (("missions/smoke.toml", "--speed", "0"), "--speed"),
    (("missions/smoke.toml", "--snapshot-every", "2"), "--out"),
    (("missions/smoke.toml", "--duration-scale", "meet=x"), "TASK=FACTOR"),
    (("missions/smoke.toml", "--duration-scale", "nope=2"), "unknown task"),
    (("missions/smoke.toml", "--robots", "1"), "too few"),
])
def test_bad_input_exits_2_with_a_message(args, msg, monkeypatch):
    monkeypatch.chdir(REPO)
    res = CliRunner().invoke(app, ["world", *args, "--connect", "tcp/127.0.0.1:9"])
    assert res.exit_code == 2, res.output
    assert msg in res.output and "Traceback" not in res.output


def test_unreachable_router_is_a_usage_error_not_a_traceback():
    res = subprocess.run([sys.executable, "-m", "muster", "world", "missions/smoke.toml",
                          "--connect", "tcp/127.0.0.1:9"], cwd=REPO, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert "muster: error:" in res.stderr and "Traceback" not in res.stderr


def test_bench_world_writes_the_json_summary(tmp_path):
    out = tmp_path / "world.json"
    res = CliRunner().invoke(app, ["bench", "world", "--robots", "12", "--objects", "20",
                                   "--seconds", "3", "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "real-time factor" in res.output
    data = json.loads(out.read_text())
    assert data["robots"] == 12 and data["objects"] == 20
    assert data["real_time_factor"] > 0
    assert 0 < data["step_ms"]["median"] <= data["step_ms"]["p99"]


def test_bench_world_on_a_library_mission(tmp_path):
    out = tmp_path / "smoke.json"
    res = CliRunner().invoke(app, ["bench", "world", "--mission", str(REPO / "missions/smoke.toml"),
                                   "--json", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["mission"] == "smoke" and data["achieved"] is True

"""The deploy/ configuration files stay valid Zenoh configurations."""

from pathlib import Path

import zenoh

DEPLOY = Path(__file__).resolve().parents[1] / "deploy"


def test_router_config_is_a_valid_zenoh_router_config():
    cfg = zenoh.Config.from_file(str(DEPLOY / "router.json5"))
    assert cfg.get_json("mode") == '"router"'
    assert cfg.get_json("scouting/multicast/enabled") == "false"

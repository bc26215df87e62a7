"""The generated router ACL covers every key a process really publishes, and nothing else."""

from __future__ import annotations

import pytest

from muster.acl import AclError, access_control, permits
from muster.cmd_deploy import acl_text
from protocol import messages as m
from protocol.keys import MONITOR_NODE, PUBLISHERS, WORLD_NODE, KeySpace, families
from tests.protocol.wire_strategies import EXAMPLES

ROBOTS = ["r1", "r2", "r3"]
KEYS = KeySpace("smoke")
# Who really publishes each body type (docs/protocol.md): everything else is a robot's.
PUBLISHER_OF = {m.TaskEvent: WORLD_NODE, m.WorldState: WORLD_NODE, m.BodyState: WORLD_NODE,
                m.ObjectsMoved: WORLD_NODE, m.MissionDoc: MONITOR_NODE, m.Fault: "operator"}
REPLIES = (m.Snapshot, m.MissionDoc)  # sent as replies to queries, not puts


def test_every_key_family_has_publishers() -> None:
    assert set(PUBLISHERS) == set(families())


@pytest.mark.parametrize("by", ["users", "tls"])
def test_every_body_type_is_allowed_on_its_key_for_its_publisher_only(by: str) -> None:
    acl = access_control("smoke", ROBOTS, by=by)
    assert {type(b) for b in EXAMPLES.values()} == set(m.BODY_TYPES)  # every type is tried
    for body in EXAMPLES.values():
        sender = PUBLISHER_OF.get(type(body), "r1")
        if isinstance(body, m.Snapshot):
            sender = body.node
        key = KEYS.for_body(sender, body)
        kind = "reply" if isinstance(body, REPLIES) else "put"
        assert permits(acl, sender, kind, key), (sender, kind, key)
        others = {"r2", WORLD_NODE, MONITOR_NODE, "operator"} - {sender}
        assert [o for o in others if permits(acl, o, kind, key)] == [], key


def test_robots_may_put_only_their_own_keys() -> None:
    acl = access_control("smoke", ROBOTS)
    assert permits(acl, "r1", "put", KEYS.bid("t1", "r1"))
    assert permits(acl, "r1", "put", KEYS.cmd("r1"))
    assert permits(acl, "r1", "liveliness_token", KEYS.alive("r1"))
    for key in (KEYS.bid("t1", "r2"), KEYS.join("t1", "r2"), KEYS.cmd("r2"), KEYS.task("t1"),
                KEYS.world_state(), KEYS.status("r2"), "muster/v1/other/status/r1"):
        assert not permits(acl, "r1", "put", key), key
    assert not permits(acl, "r1", "liveliness_token", KEYS.alive("r2"))
    # Everyone of the mission reads everything in it; nobody outside it (default deny).
    assert permits(acl, "r1", "put", KEYS.status("r2"), flow="egress")
    assert not permits(acl, "intruder", "declare_subscriber", KEYS.all())


def test_the_monitor_puts_nothing_and_answers_its_own_queries() -> None:
    acl = access_control("smoke", ROBOTS)
    assert not any(permits(acl, MONITOR_NODE, "put", KEYS.family_all(f).replace("**", "x"))
                   for f in families() if f != "world")
    assert permits(acl, MONITOR_NODE, "declare_subscriber", KEYS.all())
    assert permits(acl, MONITOR_NODE, "reply", KEYS.mission_key())
    assert not permits(acl, "r1", "reply", KEYS.mission_key())


def test_a_robot_named_like_a_reserved_subject_is_refused() -> None:
    with pytest.raises(AclError, match="'world' is used twice"):
        access_control("smoke", ["r1", "world"])


def test_the_printed_config_is_a_zenoh_router_config_with_that_acl() -> None:
    import zenoh

    text = acl_text("missions/smoke.toml", by="tls", listen=["tls/127.0.0.1:7448"],
                    dictionary_file="/etc/muster/users.txt")
    cfg = zenoh.Config.from_json5(text)
    assert cfg.get_json("access_control/enabled") == "true"
    assert '"cert_common_names":["r1"]' in cfg.get_json("access_control/subjects")
    assert cfg.get_json("transport/auth/usrpwd/dictionary_file") == '"/etc/muster/users.txt"'

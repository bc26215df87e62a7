"""The router access control of one mission, generated from the key space (issue 16).

Zenoh 1.x ACL (docs/zenoh.md §11, deploy/README.md): default deny; each rule allows some
message kinds in some flows on some key expressions, and policies give rules to subjects
(usernames or TLS certificate common names). Every rule here is derived from
`protocol.keys.PUBLISHERS` and the key shapes of `protocol.keys`, never written by hand, so a
new key family cannot be forgotten: without an entry in PUBLISHERS it has no owner at all.

What each subject may do at its router (ingress, what it sends):
- robot r: put on its own keys (status/r, intent/*/r, bid/*/r, join/*/r, cmd/r, ...), its
  liveliness token alive/r, its queryable snapshot/r and the replies on it;
- world: put on task/* and world/** (state, bodies, objects), alive/world, snapshot/world;
- monitor: no put at all; alive/monitor, its queryables snapshot/monitor and mission;
- operator (muster up's launcher, kill, revive): put on fault/*;
- every one of them: subscribe and query anywhere in the mission's key space;
- router (the other hosts' routers): everything in the mission's key space, both ways.
Egress (what the router delivers to a subject) is open within the mission: reading is not the
threat; writing under somebody else's name is.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from protocol.keys import (MONITOR_NODE, OPERATOR, PUBLISHERS, ROBOT, WORLD, WORLD_NODE,
                           KeySpace, families, id_chunks)

MONITOR = "monitor"
ROUTER = "router"
OPERATOR_NAME = "operator"  # the username / CN of the operator's tools
ROUTER_NAME = "router"  # the username / CN other routers present
SUBJECT_FIELDS = {"users": "usernames", "tls": "cert_common_names"}

READ = ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query", "query"]
EVERY_MESSAGE = ["put", "delete", "query", "reply", "declare_subscriber", "declare_queryable",
                 "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"]


class AclError(ValueError):
    """A subject name the ACL cannot use (e.g. a robot named like a reserved subject)."""


@dataclass(frozen=True)
class Member:
    """One subject of the ACL: its role and its name (its node id, username or CN)."""

    role: str
    name: str


def members(robots: Iterable[str], *, operator: str = OPERATOR_NAME,
            router: str = ROUTER_NAME) -> list[Member]:
    """The mission's subjects: every robot, the world, the monitor, the operator, the routers."""
    out = [Member(ROBOT, r) for r in robots]
    out += [Member(WORLD, WORLD_NODE), Member(MONITOR, MONITOR_NODE),
            Member(OPERATOR, operator), Member(ROUTER, router)]
    seen: set[str] = set()
    for m in out:
        if m.name in seen:
            raise AclError(f"subject name {m.name!r} is used twice (a robot may not be called "
                           "world, monitor, operator or router in a secured run)")
        seen.add(m.name)
    return out


def own_keyexpr(keys: KeySpace, family: str, role: str, node: str) -> str:
    """The key expression under which `node` (of `role`) publishes `family`."""
    if family == "world":
        return f"{keys.prefix}/world/**"  # state, objects and body/<robot>: all the world's
    if family == "task" or (family == "fault" and role == OPERATOR):
        return f"{keys.prefix}/{family}/*"  # the world's alone / any tool's own node id
    n = id_chunks(family)
    if n == 0:
        return f"{keys.prefix}/{family}"
    return "/".join([keys.prefix, family] + ["*"] * (n - 1) + [node])


def _messages(family: str) -> list[str]:
    if family == "alive":
        return ["liveliness_token"]
    if family in ("snapshot", "mission"):
        return ["declare_queryable", "reply"]
    return ["put"]


def _rules_of(keys: KeySpace, m: Member) -> list[dict[str, Any]]:
    everything = [keys.all()]
    if m.role == ROUTER:
        return [_rule(f"{m.name}_all", ["ingress", "egress"], EVERY_MESSAGE, everything)]
    rules = [_rule(f"{m.name}_read", ["ingress"], READ, everything),
             _rule(f"{m.name}_receive", ["egress"], EVERY_MESSAGE, everything)]
    by_messages: dict[tuple[str, ...], list[str]] = {}
    for family in families():
        if m.role in PUBLISHERS.get(family, ()):
            expr = own_keyexpr(keys, family, m.role, m.name)
            by_messages.setdefault(tuple(_messages(family)), []).append(expr)
    for i, (messages, exprs) in enumerate(sorted(by_messages.items())):
        rules.append(_rule(f"{m.name}_own{i}", ["ingress"], list(messages), exprs))
    return rules


def _rule(rid: str, flows: list[str], messages: list[str], exprs: list[str]) -> dict[str, Any]:
    return {"id": rid, "permission": "allow", "flows": flows, "messages": messages,
            "key_exprs": exprs}


def access_control(mission_id: str, robots: Sequence[str], *, by: str = "users",
                   operator: str = OPERATOR_NAME, router: str = ROUTER_NAME) -> dict[str, Any]:
    """The `access_control` block for one mission.

    Args:
        mission_id: the mission (key prefix muster/v1/<mission>).
        robots: the fleet's robot ids (each its own subject).
        by: "users" (usernames, with usrpwd authentication) or "tls" (certificate CNs, mTLS).
        operator / router: the names the operator's tools and the other routers present.
    Raises AclError for a clash of subject names, KeyError_ for an invalid id.
    """
    field = SUBJECT_FIELDS[by]
    keys = KeySpace(mission_id)
    rules: list[dict[str, Any]] = []
    subjects: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []
    for m in members(robots, operator=operator, router=router):
        mine = _rules_of(keys, m)
        rules += mine
        subjects.append({"id": m.name, field: [m.name]})
        policies.append({"rules": [r["id"] for r in mine], "subjects": [m.name]})
    return {"enabled": True, "default_permission": "deny", "rules": rules,
            "subjects": subjects, "policies": policies}


def permits(acl: dict[str, Any], name: str, message: str, key: str,
            flow: str = "ingress") -> bool:
    """Whether the generated `acl` lets subject `name` send (`flow` ingress) or receive (egress)
    `message` on the concrete `key`: the same inclusion rule as Zenoh's (docs/zenoh.md §11)."""
    import zenoh

    subjects = {s["id"] for s in acl["subjects"]
                if name in s.get("usernames", []) + s.get("cert_common_names", [])}
    rule_ids = {r for p in acl["policies"] if subjects & set(p["subjects"]) for r in p["rules"]}
    target = zenoh.KeyExpr(key)
    return any(r["id"] in rule_ids and flow in r["flows"] and message in r["messages"]
               and any(zenoh.KeyExpr(e).includes(target) for e in r["key_exprs"])
               for r in acl["rules"])


def router_document(acl: dict[str, Any], *, listen: Sequence[str],
                    connect: Sequence[str] = (),
                    dictionary_file: str | None = None) -> dict[str, Any]:
    """A whole router config around `acl`: endpoints, multicast off and, with
    `dictionary_file`, user/password authentication (lines `user:password`)."""
    doc: dict[str, Any] = {"mode": "router", "listen": {"endpoints": list(listen)},
                           "connect": {"endpoints": list(connect)},
                           "scouting": {"multicast": {"enabled": False}}}
    if dictionary_file is not None:
        doc["transport"] = {"auth": {"usrpwd": {"dictionary_file": dictionary_file}}}
    doc["access_control"] = acl
    return doc


def render(doc: dict[str, Any], comment: str) -> str:
    """JSON5 text of a config (JSON is JSON5), headed by `//` comment lines."""
    import json

    head = "".join(f"// {line}\n" for line in comment.splitlines())
    return head + json.dumps(doc, indent=2) + "\n"

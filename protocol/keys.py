"""Key expressions of the v1 key space: `muster/v1/<mission>/...` (docs/protocol.md).

Builders validate every id they are given, so no key with a slash, wildcard or space can be made;
`parse_key` is the inverse and tells which family a concrete key belongs to and who may publish
on it (the id a receiver compares with the envelope's sender).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

from .messages import (PROTOCOL_MAJOR, Auction, Award, Bid, Body, BodyState, Command,
                       Extension, Fault, Intent, Join, Leave, MissionDoc, NoBid, ObjectsMoved,
                       Snapshot, Status, TaskEvent, WorldState)

ROOT = "muster"
VERSION_CHUNK = f"v{PROTOCOL_MAJOR}"
WORLD_NODE = "world"  # the world process's node id; it signs task/ and world/ keys
MONITOR_NODE = "monitor"  # the monitor process's node id (it serves snapshot/monitor and mission)
# The families every robot subscribes to whole (the agent runtime and `muster sim` alike): bids
# (only for their auctioneer) and joins (only for the possible members) are heard per task,
# when the decision core asks with `Listen`.
ROBOT_FAMILIES = ("status", "intent", "auction", "award", "leave", "task")

_ID_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}$")


class KeyError_(ValueError):
    """An id or key that is not valid in the v1 key space."""


def valid_id(value: object) -> bool:
    """True when `value` is a usable id: 1–64 chars of [A-Za-z0-9_.-], not starting with . or -."""
    return isinstance(value, str) and _valid_str_id(value)


@lru_cache(maxsize=65536)
def _valid_str_id(value: str) -> bool:
    return _ID_RE.fullmatch(value) is not None


def check_id(value: object, what: str = "id") -> str:
    if not valid_id(value):
        raise KeyError_(f"invalid {what} {value!r}: use 1-64 characters of A-Z a-z 0-9 _ . - "
                        "(no slashes, wildcards or spaces), not starting with '.' or '-'")
    return value  # type: ignore[return-value]


# Families whose last chunk is the publisher's id, and how many id chunks follow the family name.
_FAMILIES: dict[str, int] = {
    "alive": 1, "status": 1, "intent": 2, "auction": 2, "bid": 2, "award": 2, "join": 2,
    "leave": 2, "task": 1, "world": 1, "cmd": 1, "mission": 0, "snapshot": 1, "fault": 1,
    "ext": 2,  # 1.3: ext/<strategy>/<sender>, a strategy's own messages
}

# Who publishes each family. Robots, the world and the monitor publish only on keys that end with
# their own id (ParsedKey.publisher); task/ and world/ are the world's alone; the operator's
# tools (muster up's launcher, kill, revive) inject fault/<tool>. Liveliness tokens (alive/) and
# queryable replies (snapshot/, mission) are published too. The router ACL (muster/acl.py) is
# generated from this table, so a family without an entry here cannot be published in a secured
# run (tests/muster/test_acl.py checks every family has one).
ROBOT, WORLD, MONITOR, OPERATOR = "robot", "world", "monitor", "operator"
PUBLISHERS: dict[str, tuple[str, ...]] = {
    "alive": (ROBOT, WORLD, MONITOR), "status": (ROBOT,), "intent": (ROBOT,),
    "auction": (ROBOT,), "bid": (ROBOT,), "award": (ROBOT,), "join": (ROBOT,),
    "leave": (ROBOT,), "ext": (ROBOT,), "cmd": (ROBOT,), "task": (WORLD,), "world": (WORLD,),
    "snapshot": (ROBOT, WORLD, MONITOR), "mission": (MONITOR,), "fault": (OPERATOR,),
}


def id_chunks(family: str) -> int:
    """How many id chunks follow `family` in its keys (world/ keys have their own shapes)."""
    if family not in _FAMILIES:
        raise KeyError_(f"unknown key family {family!r}")
    return _FAMILIES[family]


def families() -> tuple[str, ...]:
    """Every key family of the v1 key space."""
    return tuple(_FAMILIES)


@dataclass(frozen=True)
class ParsedKey:
    mission: str
    family: str
    parts: tuple[str, ...]

    @property
    def publisher(self) -> str:
        """The node allowed to publish on this key (compared with the envelope sender)."""
        if self.family in ("task", "world"):
            return WORLD_NODE
        return self.parts[-1] if self.parts else ""

    @property
    def task(self) -> str | None:
        if self.family in ("intent", "auction", "bid", "award", "join", "leave", "task"):
            return self.parts[0]
        return None


@dataclass(frozen=True)
class KeySpace:
    """All keys of one mission. `KeySpace("warehouse").status("r1")` -> muster/v1/warehouse/status/r1."""

    mission: str

    def __post_init__(self) -> None:
        check_id(self.mission, "mission id")

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{VERSION_CHUNK}/{self.mission}"

    def _key(self, family: str, *ids: str) -> str:
        for i in ids:
            check_id(i)
        return "/".join((self.prefix, family) + ids)

    def all(self) -> str:
        return f"{self.prefix}/**"

    def alive(self, node: str) -> str:
        return self._key("alive", node)

    def alive_all(self) -> str:
        return f"{self.prefix}/alive/*"

    def status(self, robot: str) -> str:
        return self._key("status", robot)

    def intent(self, task: str, robot: str) -> str:
        return self._key("intent", task, robot)

    def auction(self, task: str, robot: str) -> str:
        return self._key("auction", task, robot)

    def bid(self, task: str, robot: str) -> str:
        return self._key("bid", task, robot)

    def bids(self, task: str) -> str:
        """Every bid for one task (what its auctioneer listens to)."""
        check_id(task)
        return f"{self.prefix}/bid/{task}/*"

    def joins(self, task: str) -> str:
        """Every join for one task (what its possible members listen to)."""
        check_id(task)
        return f"{self.prefix}/join/{task}/*"

    def award(self, task: str, robot: str) -> str:
        return self._key("award", task, robot)

    def join(self, task: str, robot: str) -> str:
        return self._key("join", task, robot)

    def leave(self, task: str, robot: str) -> str:
        return self._key("leave", task, robot)

    def task(self, task: str) -> str:
        return self._key("task", task)

    def ext(self, strategy: str, robot: str) -> str:
        return self._key("ext", strategy, robot)

    def exts(self, strategy: str) -> str:
        """Every robot's messages of one strategy (what the robots running it listen to)."""
        check_id(strategy, "strategy name")
        return f"{self.prefix}/ext/{strategy}/*"

    def world_state(self) -> str:
        return f"{self.prefix}/world/state"

    def world_body(self, robot: str) -> str:
        """One robot's body (what its agent reads instead of the whole world/state)."""
        check_id(robot)
        return f"{self.prefix}/world/body/{robot}"

    def world_objects(self) -> str:
        return f"{self.prefix}/world/objects"

    def cmd(self, robot: str) -> str:
        return self._key("cmd", robot)

    def fault(self, node: str) -> str:
        return self._key("fault", node)

    def mission_key(self) -> str:
        return f"{self.prefix}/mission"

    def snapshot(self, node: str) -> str:
        return self._key("snapshot", node)

    def snapshot_all(self) -> str:
        return f"{self.prefix}/snapshot/*"

    def robot_keyexprs(self, strategy_messages: str | None = None) -> list[str]:
        """What every robot subscribes to whole (ROBOT_FAMILIES), and its strategy's own
        messages when it has some (the agent runtime and `muster sim` alike)."""
        out = [self.family_all(f) for f in ROBOT_FAMILIES]
        if strategy_messages:
            out.append(self.exts(strategy_messages))
        return out

    def family_all(self, family: str) -> str:
        """Wildcard over one family, e.g. family_all("bid") -> muster/v1/<m>/bid/**."""
        if family not in _FAMILIES:
            raise KeyError_(f"unknown key family {family!r}")
        return f"{self.prefix}/{family}/**"

    def for_body(self, sender: str, body: Body) -> str:
        """The key a body is published on by `sender` (every agent key ends with its own id)."""
        match body:
            case Status():
                return self.status(sender)
            case Intent():
                return self.intent(body.task, sender)
            case Auction():
                return self.auction(body.task, sender)
            case Bid() | NoBid():
                return self.bid(body.task, sender)
            case Award():
                return self.award(body.task, sender)
            case Join():
                return self.join(body.task, sender)
            case Leave():
                return self.leave(body.task, sender)
            case TaskEvent():
                return self.task(body.task)
            case WorldState():
                return self.world_state()
            case BodyState():
                return self.world_body(body.robot.id)
            case ObjectsMoved():
                return self.world_objects()
            case Command():
                return self.cmd(body.robot)
            case Fault():
                return self.fault(sender)
            case Snapshot():
                return self.snapshot(sender)
            case MissionDoc():
                return self.mission_key()
            case Extension():
                return self.ext(body.strategy, sender)
        raise KeyError_(f"no key for body type {type(body).__name__}")


@lru_cache(maxsize=65536)
def parse_key(key: str) -> ParsedKey:
    """Parse a concrete v1 key; raises KeyError_ for anything outside the key space."""
    chunks = key.split("/")
    if len(chunks) < 4 or chunks[0] != ROOT or chunks[1] != VERSION_CHUNK:
        raise KeyError_(f"not a {ROOT}/{VERSION_CHUNK} key: {key!r}")
    mission, family, parts = chunks[2], chunks[3], tuple(chunks[4:])
    check_id(mission, "mission id")
    if family not in _FAMILIES:
        raise KeyError_(f"unknown key family {family!r} in {key!r}")
    if family == "world":
        if parts not in (("state",), ("objects",)) and (len(parts) != 2 or parts[0] != "body"):
            raise KeyError_(f"unknown world key {key!r}")
    elif len(parts) != _FAMILIES[family]:
        raise KeyError_(f"key {key!r}: family {family!r} takes {_FAMILIES[family]} id chunk(s)")
    for p in parts:
        check_id(p)
    return ParsedKey(mission, family, parts)

"""muster protocol v1: message types, the msgpack codec, the key space and the bus interface.

The specification is docs/protocol.md. Bus implementations live in `protocol.memory_bus` and
`protocol.zenoh_bus`; they are not imported here, so importing `protocol` never loads Zenoh.
"""

from .bus import (Bus, BusStats, LivelinessHandler, MessageHandler, QueryHandler,
                  Subscription)
from .codec import MAX_PAYLOAD, decode, encode, make_envelope
from .errors import ForeignVersion, ProtocolError
from .keys import WORLD_NODE, KeyError_, KeySpace, ParsedKey, check_id, parse_key, valid_id
from .messages import (BODY_BY_TYPE, BODY_TYPES, COMMAND_KINDS, FAULT_KINDS, LEAVE_REASONS,
                       MAX_ID_LEN, MAX_LIST_LEN, MAX_TEXT_LEN, NO_BID_REASONS, NODE_ROLES,
                       PROTOCOL_MAJOR, PROTOCOL_MINOR, PROTOCOL_VERSION, ROBOT_STATES,
                       TASK_EVENT_STATES, Auction, Award, Bid, Body, Command, Envelope, Fault,
                       Intent, Join, Leave, Member, MissionDoc, NoBid, ObjectState, RobotState,
                       Role, Snapshot, Status, TaskBelief, TaskEvent, WorldState)

__all__ = [
    # messages
    "Auction", "Award", "Bid", "Body", "Command", "Envelope", "Fault", "Intent", "Join", "Leave",
    "Member", "MissionDoc", "NoBid", "ObjectState", "RobotState", "Role", "Snapshot", "Status",
    "TaskBelief", "TaskEvent", "WorldState", "BODY_BY_TYPE", "BODY_TYPES",
    "COMMAND_KINDS", "FAULT_KINDS", "LEAVE_REASONS", "NO_BID_REASONS", "NODE_ROLES",
    "ROBOT_STATES", "TASK_EVENT_STATES", "MAX_ID_LEN", "MAX_LIST_LEN", "MAX_TEXT_LEN",
    "PROTOCOL_MAJOR", "PROTOCOL_MINOR", "PROTOCOL_VERSION",
    # codec
    "MAX_PAYLOAD", "decode", "encode", "make_envelope", "ForeignVersion", "ProtocolError",
    # keys
    "WORLD_NODE", "KeyError_", "KeySpace", "ParsedKey", "check_id", "parse_key", "valid_id",
    # bus interface
    "Bus", "BusStats", "LivelinessHandler", "MessageHandler", "QueryHandler", "Subscription",
]

"""The one exception the wire codec raises (docs/protocol.md §Receiving).

`decode` raises `ProtocolError` for anything a peer could send that is not a valid v1 message;
receivers count it by `code` and drop the message. `encode` raises it too, for a message of ours
that would not decode: that one is our bug, and the caller should let it surface.
"""

from __future__ import annotations

# Stable reasons, for counters such as `BusStats.rejected` (docs/protocol.md §Receiving).
TOO_LARGE = "too_large"
NOT_MSGPACK = "not_msgpack"
BAD_ENVELOPE = "bad_envelope"
FOREIGN_VERSION = "foreign_version"
UNKNOWN_TYPE = "unknown_type"
BAD_BODY = "bad_body"
UNENCODABLE = "unencodable"


class ProtocolError(ValueError):
    """Bytes that are not a valid protocol v1 message (or a message that cannot be encoded).

    `code` is one of the reason constants of this module; `path` names the offending field, e.g.
    "body.robots[3].x" ("" when the fault is not in one field); `detail` says what is wrong.
    """

    def __init__(self, detail: str, *, code: str = BAD_BODY, path: str = "") -> None:
        super().__init__(f"{path}: {detail}" if path else detail)
        self.detail = detail
        self.code = code
        self.path = path

    def at(self, part: str) -> ProtocolError:
        """The same error one level up: `part` is a field name or an "[index]"."""
        if not self.path:
            path = part
        elif self.path.startswith("["):
            path = part + self.path
        else:
            path = f"{part}.{self.path}"
        return ProtocolError(self.detail, code=self.code, path=path)


class ForeignVersion(ProtocolError):
    """A message of another major version: never decoded, counted and logged once per sender.

    `sender` is the envelope's sender when it is a valid id, else ""; `version` is what the
    envelope claimed, e.g. (2, 0).
    """

    def __init__(self, sender: str, version: tuple[int, ...]) -> None:
        shown = ".".join(str(v) for v in version)
        super().__init__(f"foreign protocol version {shown} from {sender or '?'!s}",
                         code=FOREIGN_VERSION, path="version")
        self.sender = sender
        self.version = version

"""A small TOML 1.0 writer: enough for mission files, round-trip tested against tomllib.

The dependency list has no TOML writer, and ours needs only tables, arrays of tables, strings,
numbers, booleans, arrays and inline tables. A `dict` value becomes a `[table]`, a non-empty list
of dicts an `[[array.of.tables]]`; wrap a dict in `Inline` to write it as `{a = 1}` instead.
Dates and times are not supported (TypeError).
"""

from __future__ import annotations

import math
import re
from typing import Any

_BARE = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
            "\r": "\\r"}


class Inline(dict):
    """A table written inline on one line: `caps = {push = 1.0}`."""


def dumps(doc: dict[str, Any]) -> str:
    """TOML text for `doc`; `tomllib.loads(dumps(doc)) == doc` for every supported value."""
    lines: list[str] = []
    _table(lines, (), doc, aot=False)
    return "\n".join(lines).lstrip("\n") + "\n"


def key(k: str) -> str:
    return k if _BARE.fullmatch(k) else string(k)


def string(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def value(v: Any) -> str:
    """One TOML value on one line (dicts become inline tables here)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest round-tripping form; always has '.', 'e' or is nan/inf
    if isinstance(v, str):
        return string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _is_table(v: Any) -> bool:
    return isinstance(v, dict) and not isinstance(v, Inline)


def _is_aot(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and bool(v) and all(_is_table(x) for x in v)


def _table(lines: list[str], path: tuple[str, ...], d: dict[str, Any], aot: bool) -> None:
    simple = [(k, v) for k, v in d.items() if not _is_table(v) and not _is_aot(v)]
    subtables = [(k, v) for k, v in d.items() if _is_table(v)]
    arrays = [(k, v) for k, v in d.items() if _is_aot(v)]
    name = ".".join(key(p) for p in path)
    if aot:
        lines += ["", f"[[{name}]]"]
    elif path and (simple or not (subtables or arrays)):
        # A table holding only sub-tables is defined implicitly by their headers.
        lines += ["", f"[{name}]"]
    lines += [f"{key(k)} = {value(v)}" for k, v in simple]
    for k, v in subtables:
        _table(lines, path + (k,), v, aot=False)
    for k, v in arrays:
        for element in v:
            _table(lines, path + (k,), element, aot=True)

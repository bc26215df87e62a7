"""Typed reading of parsed TOML tables, collecting every problem instead of stopping at the first.

The loader walks the document with one `Table` reader per TOML table; each `get` converts a value
with a *kind* (a function that returns the converted value or raises `Bad` saying what was
expected), and `done()` reports every key nobody asked for: mission files never have silently
ignored keys (STYLE.md, "Configuration and mission files").
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from typing import Any

from protocol.keys import valid_id

from .errors import Problem

MISSING: Any = object()


class Bad(Exception):
    """A value of the wrong kind; the text says what was expected."""


class Problems:
    """Collects the problems of one file."""

    def __init__(self, file: str):
        self.file = file
        self.items: list[Problem] = []

    def add(self, where: str, message: str) -> None:
        self.items.append(Problem(self.file, where, message))

    def __len__(self) -> int:
        return len(self.items)


def show(value: Any) -> str:
    """A short description of a TOML value for messages: its TOML type and a clipped repr."""
    names = {bool: "boolean", int: "integer", float: "float", str: "string", list: "array",
             dict: "table"}
    kind = next((n for t, n in names.items() if isinstance(value, t)), type(value).__name__)
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{kind} {text}"


def join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


class Table:
    """Reader for one TOML table at path `where` (e.g. "tasks[3] (id 'push-1')")."""

    def __init__(self, data: dict[str, Any], where: str, problems: Problems):
        self.data = data
        self.where = where
        self.problems = problems
        self.asked: list[str] = []
        self.failed = False  # some field could not be read: skip meaning checks on it

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, kind: Callable[[Any], Any], default: Any = MISSING,
            expected: str = "") -> Any:
        """The value of `key` converted by `kind`; `default` when absent (MISSING = required).

        On a problem (missing or wrong kind) it is recorded and `default` (or None) is returned.
        """
        self.asked.append(key)
        if key not in self.data:
            if default is MISSING:
                what = expected or getattr(kind, "expected", "a value")
                self.fail(key, f"missing required field: expected {what}")
                return None
            return default
        try:
            return kind(self.data[key])
        except Bad as exc:
            self.fail(key, f"expected {exc}, got {show(self.data[key])}")
            return None if default is MISSING else default

    def fail(self, key: str, message: str) -> None:
        self.failed = True
        self.problems.add(join(self.where, key), message)

    def done(self, extra_allowed: tuple[str, ...] = ()) -> None:
        """Report every key that was not read: typos are errors, never ignored."""
        allowed = list(dict.fromkeys(self.asked + list(extra_allowed)))
        for key in self.data:
            if key in allowed:
                continue
            hint = difflib.get_close_matches(key, allowed, n=1)
            tip = f"did you mean '{hint[0]}'?" if hint else (
                f"allowed here: {', '.join(allowed)}" if allowed else "nothing is allowed here")
            self.problems.add(join(self.where, key), f"unknown key '{key}': {tip}")


# --------------------------------------------------------------------------------------------
# Kinds: value -> converted value, or raise Bad("what was expected").


def _kind(expected: str) -> Callable[[Callable[[Any], Any]], Callable[[Any], Any]]:
    def wrap(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
        fn.expected = expected  # type: ignore[attr-defined]
        return fn
    return wrap


@_kind("a string")
def string(v: Any) -> str:
    if not isinstance(v, str):
        raise Bad("a string")
    return v


@_kind("an id (1-64 characters of A-Z a-z 0-9 _ . -, not starting with '.' or '-')")
def ident(v: Any) -> str:
    if not valid_id(v):
        raise Bad(ident.expected)  # type: ignore[attr-defined]
    return v


@_kind("a number")
def number(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise Bad("a finite number")
    return float(v)


@_kind("an integer")
def integer(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise Bad("an integer")
    return v


@_kind("true or false")
def boolean(v: Any) -> bool:
    if not isinstance(v, bool):
        raise Bad("true or false")
    return v


@_kind("a table")
def table(v: Any) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise Bad("a table")
    return v


@_kind("an array of tables")
def tables(v: Any) -> list[dict[str, Any]]:
    if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
        raise Bad("an array of tables")
    return v


def numbers(n: int, expected: str) -> Callable[[Any], tuple[float, ...]]:
    """An array of exactly n finite numbers."""
    @_kind(expected)
    def conv(v: Any) -> tuple[float, ...]:
        if not isinstance(v, list) or len(v) != n:
            raise Bad(expected)
        try:
            return tuple(number(x) for x in v)
        except Bad:
            raise Bad(expected) from None
    return conv


point = numbers(2, "a point [x, y] of two numbers")
rect = numbers(4, "a rectangle [xmin, ymin, xmax, ymax] of four numbers")
window = numbers(2, "a time window [earliest, latest] of two numbers")
size = numbers(2, "a size [width, height] of two numbers")


@_kind("a pose [x, y] or [x, y, theta] of numbers")
def pose(v: Any) -> tuple[float, float, float]:
    if not isinstance(v, list) or len(v) not in (2, 3):
        raise Bad(pose.expected)  # type: ignore[attr-defined]
    try:
        vals = [number(x) for x in v]
    except Bad:
        raise Bad(pose.expected) from None  # type: ignore[attr-defined]
    return (vals[0], vals[1], vals[2] if len(vals) == 3 else 0.0)


@_kind("an array of points [[x, y], ...]")
def points(v: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(v, list):
        raise Bad(points.expected)  # type: ignore[attr-defined]
    try:
        return tuple(point(p) for p in v)  # type: ignore[misc]
    except Bad:
        raise Bad(points.expected) from None  # type: ignore[attr-defined]


@_kind("an array of ids")
def idents(v: Any) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(valid_id(x) for x in v):
        raise Bad("an array of ids (strings of A-Z a-z 0-9 _ . -)")
    return tuple(v)

"""Key-expression matching of the memory bus agrees with zenoh's own KeyExpr."""

from __future__ import annotations

import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol.keyexpr import KeyExprError, check_keyexpr, intersects, matches

CHUNKS = st.sampled_from(["a", "b", "ab", "*", "**"])
KEYEXPRS = st.lists(CHUNKS, min_size=1, max_size=6).map("/".join)


def zenoh_keyexpr(text: str) -> zenoh.KeyExpr | None:
    try:
        return zenoh.KeyExpr(text)
    except zenoh.ZError:
        return None


@settings(max_examples=500, deadline=None)
@given(KEYEXPRS, KEYEXPRS)
def test_intersects_agrees_with_zenoh(a, b):
    za, zb = zenoh_keyexpr(a), zenoh_keyexpr(b)
    if za is None or zb is None:  # non-canonical: both sides refuse it
        bad = a if za is None else b
        with pytest.raises(KeyExprError):
            check_keyexpr(bad)
        return
    assert check_keyexpr(a) == a and check_keyexpr(b) == b
    assert intersects(a, b) == za.intersects(zb) == intersects(b, a)


@pytest.mark.parametrize("keyexpr, key, expected", [
    ("muster/v1/m/**", "muster/v1/m/status/r1", True),
    ("muster/v1/m/**", "muster/v1/m", True),  # ** matches zero chunks
    ("muster/v1/m/alive/*", "muster/v1/m/alive/r1", True),
    ("muster/v1/m/alive/*", "muster/v1/m/alive/r1/x", False),  # * is exactly one chunk
    ("muster/v1/m/alive/*", "muster/v1/m/alive", False),
    ("muster/v1/m/bid/**", "muster/v1/m/bid/t1/r2", True),
    ("muster/v1/*/status/r1", "muster/v1/other/status/r1", True),
    ("muster/**/r1", "muster/v1/m/intent/t1/r1", True),
    ("muster/**/r1", "muster/v1/m/intent/t1/r2", False),
    ("muster/v1/m/status/r1", "muster/v1/m/status/r1", True),
    ("muster/v1/m/status/r1", "muster/v1/m/status/r10", False),
])
def test_matches_examples(keyexpr, key, expected):
    assert matches(keyexpr, key) is expected
    assert zenoh.KeyExpr(keyexpr).intersects(zenoh.KeyExpr(key)) is expected


@pytest.mark.parametrize("bad", ["", "a//b", "/a", "a/", "a?b", "a#b", "a$*", "a*/b",
                                 "**/*", "a/**/**"])
def test_invalid_key_expressions_are_refused(bad):
    with pytest.raises(KeyExprError):
        check_keyexpr(bad)

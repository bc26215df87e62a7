"""The TOML writer round-trips through tomllib (hypothesis), and missions through the loader."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

from hypothesis import given, settings
from hypothesis import strategies as st

from missions.dump import dumps_mission
from missions.generate import ALL_KINDS, random_mission, warehouse_like
from missions.loader import loads_mission
from missions.toml_write import Inline, dumps, string

keys = st.text(min_size=0, max_size=8)
scalars = (st.booleans() | st.integers(-(2**63), 2**63 - 1)
           | st.floats(allow_nan=False) | st.text(max_size=12))


def _values(inner):
    return (st.lists(inner, max_size=4)
            | st.dictionaries(keys, inner, max_size=4)
            | st.dictionaries(keys, inner, max_size=3).map(Inline)
            | st.lists(st.dictionaries(keys, inner, max_size=3), min_size=1, max_size=3))


values = st.recursive(scalars, _values, max_leaves=20)
documents = st.dictionaries(keys, values, max_size=6)


@settings(max_examples=400, deadline=None)
@given(documents)
def test_round_trip(doc) -> None:
    assert tomllib.loads(dumps(doc)) == doc


@given(st.text())
def test_strings(s: str) -> None:
    assert tomllib.loads(f"x = {string(s)}")["x"] == s


def test_special_floats_and_layout() -> None:
    text = dumps({"a": {"b": {}}, "f": [math.inf, -math.inf, 1e300, -0.0, 5e-324],
                  "t": [{"x": 1, "sub": {"y": [Inline(z=1)]}}, {}]})
    back = tomllib.loads(text)
    assert back["f"][:3] == [math.inf, -math.inf, 1e300]
    assert back["a"] == {"b": {}} and back["t"][1] == {} and back["t"][0]["sub"]["y"] == [{"z": 1}]
    assert math.isnan(tomllib.loads(dumps({"n": math.nan}))["n"])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n_tasks=st.integers(1, 40), n_robots=st.integers(1, 12))
def test_random_missions_round_trip(seed: int, n_tasks: int, n_robots: int) -> None:
    m = random_mission(n_tasks, n_robots, seed=seed, kinds=ALL_KINDS)
    assert replace(loads_mission(dumps_mission(m, comment="a\nb")), source="") == m


def test_warehouse_round_trip() -> None:
    m = warehouse_like(30, 7, seed=3)
    text = dumps_mission(m)
    assert "[fleet]\ngripper = 7" in text  # counts form when it reproduces the robots
    assert replace(loads_mission(text), source="") == m

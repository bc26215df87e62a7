"""The strategy registry: every allocation strategy is one module of this package (or any module
that calls `register`), which defines a `Strategy` subclass and a `SPEC` naming it, saying what
it does in one line, and giving the typed options it takes. Adding a strategy is its module and
one line in BUILTIN (docs/core.md shows a worked example).

Options are a frozen dataclass with defaults; people give them as `--strategy-opt KEY=VALUE`
(repeatable) or a TOML file of tables named after strategies (`--strategy-opts FILE`), and
`muster up`, `muster sim` and every bench carry them unchanged to every robot's core.
"""

from __future__ import annotations

import dataclasses
import importlib
import tomllib
import typing
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..strategy import Strategy, View

# name -> the module that defines it (imported when the strategy is first asked for: a robot
# process loads only the one it runs)
BUILTIN: dict[str, str] = {
    "dptss": "agent.strategies.dptss",
    "greedy": "agent.strategies.greedy",
    "utility": "agent.strategies.utility",
    "alliance": "agent.strategies.alliance",
    "market": "agent.strategies.market",
    "cbba": "agent.strategies.cbba",
    "pso": "agent.strategies.pso",
    "qlearn": "agent.strategies.qlearn",
    "planned": "agent.strategies.planned",
}


class Unsupported(ValueError):
    """A strategy cannot run this mission: its constructor raises it, in one line naming the
    task, and the commands that run robots print that line and exit 2
    (muster.strategy_cli.refused)."""


@dataclass(frozen=True)
class NoOptions:
    """A strategy without options."""


@dataclass(frozen=True)
class StrategySpec:
    name: str
    summary: str  # one line, for --help and docs
    make: Callable[[View, Any], Strategy]  # (view, options) -> the strategy of one robot
    options: type = NoOptions  # a frozen dataclass; its fields are the options

    def defaults(self) -> Any:
        return self.options()


_registered: dict[str, StrategySpec] = {}


def register(spec: StrategySpec) -> StrategySpec:
    """Make a strategy known by its name (a module outside BUILTIN, a test's fixture)."""
    _registered[spec.name] = spec
    return spec


def names() -> tuple[str, ...]:
    """Every strategy name, the built-in ones first."""
    return tuple(BUILTIN) + tuple(n for n in _registered if n not in BUILTIN)


def get(name: str) -> StrategySpec:
    """The spec of `name`; ValueError naming the known ones when there is none."""
    if name in _registered:
        return _registered[name]
    if name not in BUILTIN:
        raise ValueError(f"unknown strategy {name!r}; known: {', '.join(names())}")
    spec = importlib.import_module(BUILTIN[name]).SPEC
    return register(spec)


def help_text() -> str:
    """`dptss (…), greedy (…)`: the strategies with their one-line summaries."""
    return "; ".join(f"{n}: {get(n).summary}" for n in names())


# ---------------------------------------------------------------------------------- options
class OptionError(ValueError):
    """An option a strategy does not have, or a value of the wrong type."""


def option_fields(spec: StrategySpec) -> dict[str, type]:
    """Option name -> its type (int, float, bool or str)."""
    hints = typing.get_type_hints(spec.options)
    return {f.name: hints[f.name] for f in dataclasses.fields(spec.options)}


def _convert(spec: StrategySpec, key: str, value: object, kind: type) -> object:
    if isinstance(value, str):
        text = value.strip()
        try:
            if kind is bool:
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                return text.lower() in ("true", "1", "yes")
            return kind(text)
        except ValueError:
            raise OptionError(f"strategy {spec.name!r} option {key}={value!r}: expected "
                              f"{kind.__name__}") from None
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise OptionError(f"strategy {spec.name!r} option {key}={value!r}: expected "
                          f"{kind.__name__}")
    return value


def make_options(spec: StrategySpec, values: Mapping[str, object]) -> Any:
    """The options dataclass from `values` (strings are converted to the option's type)."""
    fields = option_fields(spec)
    out = {}
    for key, value in values.items():
        if key not in fields:
            known = ", ".join(fields) or "none"
            raise OptionError(f"strategy {spec.name!r} has no option {key!r} (its options: "
                              f"{known})")
        out[key] = _convert(spec, key, value, fields[key])
    return spec.options(**out)


def parse_pairs(pairs: Iterable[str]) -> dict[str, str]:
    """`KEY=VALUE` strings to a dict (the last of a repeated key wins)."""
    out: dict[str, str] = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq or not key.strip():
            raise OptionError(f"--strategy-opt {pair!r}: expected KEY=VALUE")
        out[key.strip()] = value
    return out


def load_option_file(path: Path, strategy: str) -> dict[str, object]:
    """The table named after `strategy` in a TOML file ({} when it has none)."""
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise OptionError(f"--strategy-opts {path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise OptionError(f"--strategy-opts {path}: not TOML ({exc})") from None
    table = doc.get(strategy, {})
    if not isinstance(table, dict):
        raise OptionError(f"--strategy-opts {path}: [{strategy}] must be a table")
    return table


def to_pairs(spec: StrategySpec, options: Any) -> list[str]:
    """The options that differ from the defaults as KEY=VALUE (what is passed to a robot)."""
    base = spec.defaults()
    return [f"{f.name}={getattr(options, f.name)}" for f in dataclasses.fields(spec.options)
            if getattr(options, f.name) != getattr(base, f.name)]


def resolve(name: str, pairs: Iterable[str] = (), file: Path | None = None) -> tuple[
        StrategySpec, Any]:
    """The spec and options people asked for: the file's table, then the pairs over it."""
    spec = get(name)
    values: dict[str, object] = dict(load_option_file(file, name)) if file else {}
    values.update(parse_pairs(pairs))
    return spec, make_options(spec, values)

"""Errors meant for people, and the one place that turns them into exit codes."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

import typer

EXIT_OK = 0
EXIT_NOT_ACHIEVED = 1
EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad input from the user (file, flag, value): printed as is, exit code 2."""


@contextmanager
def user_errors(verbose: bool = False) -> Iterator[None]:
    """Turn UsageError and mission/protocol input errors into 'muster: error: ...' and exit 2."""
    from missions.errors import MissionError

    try:
        yield
    except (UsageError, MissionError) as exc:
        if verbose:
            raise
        for line in str(exc).splitlines() or [type(exc).__name__]:
            print(f"muster: error: {line}", file=sys.stderr)
        raise typer.Exit(EXIT_BAD_INPUT) from None

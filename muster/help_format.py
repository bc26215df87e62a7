"""How `muster ... --help` shows options: a flag without a value placeholder.

typer 0.29 prints a type in the help panel of every option, so a flag read `--headless <bool>`
as if it took a value, and whoever wrote `--headless true` got an error. A flag takes no value;
its type column stays empty (an explicit metavar is still shown).
"""

from __future__ import annotations

from typing import Any

_MARK = "_muster_bare_flags"


def show_flags_bare() -> None:
    """Make typer's help show flags without a type; once per process, idempotent."""
    from typer.core import TyperOption

    original = getattr(TyperOption, "display_type_rich", None)
    if original is None or getattr(original, _MARK, False):
        return  # an older typer (no type column) or already done

    def display_type_rich(self: Any, ctx: Any) -> str | None:
        if self.is_flag and self.metavar is None:
            return None
        return original(self, ctx)

    setattr(display_type_rich, _MARK, True)
    TyperOption.display_type_rich = display_type_rich  # type: ignore[method-assign]

"""`muster mission ...`: validate, show and import mission files."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    mission_app = typer.Typer(help="Validate, summarise and import mission files.", no_args_is_help=True)
    app.add_typer(mission_app, name="mission")

"""`muster bench ...`: benchmark commands. Each prints a table and writes JSON with --json.

Performance targets are checked here, never by timed unit tests. Each benchmark lives in its own
module (muster/bench_<name>.py) exposing `register(bench_app)`.
"""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    bench_app = typer.Typer(help="Benchmarks: print a table, write JSON (--json FILE).",
                            no_args_is_help=True)
    # One line per benchmark module; keep alphabetical.
    from . import bench_bus; bench_bus.register(bench_app)  # noqa: E702
    from . import bench_compare; bench_compare.register(bench_app)  # noqa: E702
    from . import bench_core; bench_core.register(bench_app)  # noqa: E702
    from . import bench_failover; bench_failover.register(bench_app)  # noqa: E702
    from . import bench_noise; bench_noise.register(bench_app)  # noqa: E702
    from . import bench_quality; bench_quality.register(bench_app)  # noqa: E702
    from . import bench_retirement; bench_retirement.register(bench_app)  # noqa: E702
    from . import bench_rtt; bench_rtt.register(bench_app)  # noqa: E702
    from . import bench_scale; bench_scale.register(bench_app)  # noqa: E702
    from . import bench_survey; bench_survey.register(bench_app)  # noqa: E702
    from . import bench_team_size; bench_team_size.register(bench_app)  # noqa: E702
    from . import bench_world; bench_world.register(bench_app)  # noqa: E702
    app.add_typer(bench_app, name="bench")

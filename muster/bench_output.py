"""What the benches' reports share: means, number formats, and writing the JSON with its PNG
beside it. Moved out of `muster.bench_compare` so that `bench survey` writes its report the
same way rather than with a copy."""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable
from pathlib import Path

from rich.console import Console


def mean(values: list[float], digits: int = 4) -> float | None:
    """The rounded mean; None for no values (nothing to average is not a zero)."""
    return round(statistics.fmean(values), digits) if values else None


def spread(values: list[float]) -> dict[str, float | None]:
    """`{"mean", "stdev"}` (sample stdev; 0 for one value, both None for none)."""
    if not values:
        return {"mean": None, "stdev": None}
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return {"mean": round(statistics.fmean(values), 4), "stdev": round(sd, 4)}


def outcome(value: float | None, row: dict) -> str:
    """A run's result for a progress line: the value, `not achieved`, or why it was refused."""
    if "refused" in row:
        return f"refused ({row['refused']})"
    return "not achieved" if value is None else f"{value:g}"


def plural(count: int, stem: str, one: str = "", many: str = "s") -> str:
    """`1 run`, `2 runs`; `plural(n, 'strateg', 'y', 'ies')`."""
    return f"{count} {stem}{one if count == 1 else many}"


def num(v: float | None, fmt: str) -> str:
    """`v` formatted, `-` for none."""
    return "-" if v is None else fmt.format(v)


def plot_path(json_file: str | None, plot: str | None) -> Path | None:
    """--plot FILE; else the JSON's path with .png; neither: no plot (nothing left in the cwd
    unasked)."""
    if plot:
        return Path(plot)
    return Path(json_file).with_suffix(".png") if json_file else None


def write_report(report: dict, json_file: str | None, png: Path | None, console: Console,
                 draw: Callable[[dict, Path], Path]) -> None:
    """The plot first (`draw(report, png)`, its path recorded in the report), then the JSON."""
    if png is not None:
        report["plot"] = str(draw(report, png))
        console.print(f"wrote {png}")
    if json_file:
        Path(json_file).parent.mkdir(parents=True, exist_ok=True)
        Path(json_file).write_text(json.dumps(report, indent=2), encoding="utf-8")
        console.print(f"wrote {json_file}")

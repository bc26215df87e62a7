"""`bench compare --solve-seconds T`: the reference a TOML mission's gap is measured against,
`muster solve`'s makespan (muster.solve_model), computed once per mission before any run.

A PSPLIB instance keeps its published optimum (or best known) from the table beside its suite;
a mission the solver does not cover (a recharge task) or cannot solve in T keeps none, and the
report says why.
"""

from __future__ import annotations

from dataclasses import replace

from .bench_quality import Instance
from .cmd_solve import require_ortools
from .errors import UsageError
from .inputs import load_any

SOLVE_WORKERS = 2


def check_solve_seconds(seconds: float) -> None:
    if seconds < 0:
        raise UsageError(f"--solve-seconds {seconds:g}: expected 0 (off) or a positive "
                         "time limit in seconds")
    if seconds > 0:
        require_ortools()


def reference(case: Instance, seconds: float) -> tuple[Instance, dict]:
    """The case with the solver's makespan as its optimum (when it has none and a solve is
    asked), and what the reference is: {"kind": psplib|solve|none, ...}."""
    if case.optimum is not None:
        return case, {"kind": "psplib", "makespan": case.optimum}
    if seconds <= 0:
        return case, {"kind": "none"}
    from .solve_model import Unsolvable, solve

    try:
        sol = solve(load_any(case.path), seconds, SOLVE_WORKERS)
    except Unsolvable as exc:
        return case, {"kind": "none", "reason": str(exc)}
    said = {"kind": "solve", "status": sol.status, "makespan": sol.makespan,
            "bound": sol.bound, "wall_seconds": sol.wall_seconds}
    if sol.makespan is None:
        return case, {**said, "kind": "none", "reason": f"muster solve: {sol.status}"}
    return replace(case, optimum=sol.makespan), said


def with_references(cases: list[Instance], seconds: float
                    ) -> tuple[list[Instance], dict[str, dict]]:
    """Every case with its reference, and the references by instance name."""
    done = [reference(c, seconds) for c in cases]
    return [c for c, _ in done], {c.name: ref for c, ref in done}

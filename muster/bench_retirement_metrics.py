"""What `muster bench retirement` reads off one `muster sim` run of a RETIRE mission: the
participation it earned (missions.optional.earned on the achieved tasks and their times), the
recharges it did, and whether every mandatory task was done. Apart from the bench so that the
rule for a user busy elsewhere is one small function a test can read."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from missions.model import Mission
from missions.optional import earned, mission_achieved

Spans = Mapping[str, tuple[float, float]]
TOLERANCE = 1e-6  # (sim times are floats: touching intervals are not an overlap)


def done_spans(tasks: list[dict]) -> dict[str, tuple[float, float]]:
    """task -> (start, end) of every task a run achieved (SimResult.tasks rows)."""
    return {t["id"]: (float(t["start"]), float(t["end"])) for t in tasks
            if t["state"] == "achieved" and t["start"] is not None and t["end"] is not None}


def party_busy(mission: Mission, done: Spans) -> Callable[[str, float, float, str], bool]:
    """`busy(party, start, end, task)` for `earned`: whether the party was in another done
    task during [start, end] (the span of the game `task` serves). The solver forbids that; a
    decentralized run does not (a game while its user is in telepresence), and the paper counts
    a user in a game only when they are free for it (its x_ij): runs are scored as schedules."""
    def busy(party: str, start: float, end: float, task: str) -> bool:
        served = mission.task_by_id[task].serves
        for tid, (s, e) in done.items():
            if tid in (task, served) or party not in mission.task_by_id[tid].parties:
                continue
            if s < end - TOLERANCE and start < e - TOLERANCE:
                return True
        return False
    return busy


def run_metrics(mission: Mission, tasks: list[dict]) -> dict:
    """participation, recharges and achieved of one run, from its SimResult.tasks."""
    done = done_spans(tasks)
    return {"participation": round(earned(mission, done, party_busy(mission, done)), 6),
            "recharges": sum(1 for t in mission.tasks if t.type == "recharge" and t.id in done),
            "achieved": mission_achieved(mission, done)}

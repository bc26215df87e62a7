"""What `muster bench survey` measures of one run, as SURVEY §3 reads its convergence
matrices: per robot the distance it drove and the time it converged (reached its subtask with
its coalition formed), and the 10 robots R1..R10 its Fig. 12 shows, chosen by how far each
starts from the nearest subtask. Pure functions of a mission and a run's task records, so that
they are tested on hand-made input."""

from __future__ import annotations

import math

from missions.model import Mission

CHOSEN = 10  # Fig. 12's "set of 10 chosen robots"


def start_distances(mission: Mission) -> dict[str, float]:
    """Each robot's straight-line distance from its start to the nearest subtask: no path to a
    subtask is shorter."""
    places = [mission.task_start(t) for t in mission.tasks]
    return {r.id: round(min(math.dist(r.pose[:2], p) for p in places), 3)
            for r in mission.robots}


def chosen_robots(start: dict[str, float], k: int = CHOSEN) -> list[str]:
    """`k` robots at evenly spaced ranks of the start distance, nearest first (R1) to farthest
    (Rk): the survey chose its matrices "spanning from the closest to the farthest"; ties go
    by robot id so that one mission always gives the same choice."""
    ranked = sorted(start, key=lambda r: (start[r], r))
    k = min(k, len(ranked))
    if k <= 1:
        return ranked[:k]
    return [ranked[round(i * (len(ranked) - 1) / (k - 1))] for i in range(k)]


def convergence_times(tasks: list[dict]) -> dict[str, float]:
    """Per robot, the sim time the first coalition it was in started its task (SimResult.tasks:
    the achieving coalition's `start` and `coalition`, earlier ones under `attempts`): a
    coalition starts once all its members have reached the subtask. A robot in no coalition
    never converged and is absent."""
    out: dict[str, float] = {}
    for task in tasks:
        for entry in [task, *task.get("attempts", ())]:
            if entry.get("start") is None:
                continue
            for robot in entry.get("coalition", ()):
                out[robot] = min(out.get(robot, math.inf), entry["start"])
    return out

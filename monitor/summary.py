"""One summary for every run, simulated or real, computed from its event log (DESIGN.md §8).

`summarize(events, mission)` returns exactly the keys of `muster sim --json` (mission, strategy,
robots, seed, achieved, makespan, wall_seconds, tasks, messages, messages_total, killed,
reallocations); `muster sim` builds its result with it, the launcher its `--json`, and
`muster report` its table.
"""

from __future__ import annotations

from missions.model import Mission

from .events import Event

SUMMARY_KEYS = ("mission", "strategy", "robots", "seed", "achieved", "makespan",
                "wall_seconds", "tasks", "messages", "messages_total", "killed",
                "reallocations")


def summarize(events: list[Event], mission: Mission) -> dict:
    """The run summary of `events` for `mission` (the fleet as run, e.g. after --robots N).

    - achieved: the last run_end says so, else every mission task has a task_achieved;
    - makespan (sim s): the last run_end's, else the latest first achievement;
    - wall_seconds: first to last `wall` stamp (0.0 when the log has none, as in muster sim,
      whose engine fills in its own measure);
    - tasks: per mission task its state, first start, first achievement and the coalition of
      its first start;
    - messages: the last `messages` record's counts (none: {}); reallocations: `reassigned`
      records; killed: `robot_killed` records as {robot, at}.
    """
    start = next((e for e in events if e["kind"] == "run_start"), {})
    ends = [e for e in events if e["kind"] == "run_end"]
    achieved_at: dict[str, float] = {}
    starts: dict[str, Event] = {}
    for e in events:
        if e["kind"] == "task_achieved":
            achieved_at.setdefault(e["task"], e["t"])
        elif e["kind"] == "task_started":
            starts.setdefault(e["task"], e)
    tasks = [_task(t.id, starts.get(t.id), achieved_at.get(t.id)) for t in mission.tasks]
    all_done = all(t.id in achieved_at for t in mission.tasks)
    counts = next((e.get("counts", {}) for e in reversed(events) if e["kind"] == "messages"), {})
    messages = {k: int(v) for k, v in sorted(counts.items())}
    walls = [e["wall"] for e in events if isinstance(e.get("wall"), (int, float))]
    makespan = ends[-1]["makespan"] if ends and "makespan" in ends[-1] else \
        max(achieved_at.values(), default=0.0)
    return {
        "mission": start.get("mission", mission.id),
        "strategy": start.get("strategy") or (ends[-1].get("strategy", "") if ends else ""),
        "robots": len(mission.robots),
        "seed": start.get("seed", 0),
        "achieved": bool(ends[-1].get("achieved")) if ends else all_done,
        "makespan": round(float(makespan), 6),
        "wall_seconds": round(max(walls) - min(walls), 4) if walls else 0.0,
        "tasks": tasks,
        "messages": messages,
        "messages_total": sum(messages.values()),
        "killed": [{"robot": e["robot"], "at": e["t"]} for e in events
                   if e["kind"] == "robot_killed"],
        "reallocations": sum(1 for e in events if e["kind"] == "reassigned"),
    }


def _task(task_id: str, started: Event | None, end: float | None) -> dict:
    return {
        "id": task_id,
        "state": "achieved" if end is not None else "not achieved",
        "start": round(started["t"], 6) if started else None,
        "end": round(end, 6) if end is not None else None,
        "coalition": list(started["robots"]) if started else [],
    }

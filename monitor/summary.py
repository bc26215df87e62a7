"""One summary for every run, simulated or real, computed from its event log
(docs/architecture.md §8).

`summarize(events, mission)` returns exactly the keys of `muster sim --json` (mission, strategy,
robots, seed, achieved, makespan, wall_seconds, tasks, messages, messages_total, killed,
reallocations); `muster sim` builds its result with it, the launcher its `--json`, and
`muster report` its table.
"""

from __future__ import annotations

from missions.model import Mission
from missions.optional import mission_achieved

from .events import Event
from .metrics import losses

SUMMARY_KEYS = ("mission", "strategy", "robots", "seed", "achieved", "makespan",
                "wall_seconds", "tasks", "messages", "messages_total", "killed",
                "reallocations", "deaths", "link_cuts")


def summarize(events: list[Event], mission: Mission) -> dict:
    """The run summary of `events` for `mission` (the fleet as run, e.g. after --robots N).

    - achieved: the last run_end says so, else every mission task has a task_achieved;
    - makespan (sim s): the last run_end's, else the latest first achievement; None when the
      mission was not achieved (there is no span to speak of);
    - wall_seconds: first to last `wall` stamp (0.0 when the log has none, as in muster sim,
      whose engine fills in its own measure);
    - tasks: per mission task its state, first achievement, and the start and coalition of
      the coalition that achieved it (the last to start before the achievement, among those
      the world counted on it); earlier coalitions, interrupted or given up, are listed apart
      in `attempts` (coalition, start, end, how it ended);
    - messages: the last `messages` record's counts (none: {}); reallocations: `reassigned`
      records; killed: `robot_killed` records as {robot, at};
    - deaths: robots lost for good or killed, as {robot, at, killed}; link_cuts: losses that
      were not deaths (no kill before, and the robot back later: its link, not its process),
      as {robot, lost, back}.
    """
    start = next((e for e in events if e["kind"] == "run_start"), {})
    ends = [e for e in events if e["kind"] == "run_end"]
    achieved: dict[str, Event] = {}
    starts: dict[str, list[Event]] = {}
    endings: dict[str, Event] = {}  # auction id -> how that coalition ended
    for e in events:
        kind = e["kind"]
        if kind == "task_achieved":
            achieved.setdefault(e["task"], e)
        elif kind == "task_started" and e["task"] not in achieved:
            starts.setdefault(e["task"], []).append(e)
        elif kind in ("task_interrupted", "task_stalled") and e.get("auction_id"):
            endings.setdefault(e["auction_id"], e)
    tasks = [_task(t.id, starts.get(t.id, []), achieved.get(t.id), endings)
             for t in mission.tasks]
    achieved_at = {tid: e["t"] for tid, e in achieved.items()}
    all_done = mission_achieved(mission, achieved_at)  # (optional tasks may be skipped)
    counts = next((e.get("counts", {}) for e in reversed(events) if e["kind"] == "messages"), {})
    messages = {k: int(v) for k, v in sorted(counts.items())}
    walls = [e["wall"] for e in events if isinstance(e.get("wall"), (int, float))]
    makespan = ends[-1]["makespan"] if ends and ends[-1].get("makespan") is not None else \
        max(achieved_at.values(), default=0.0)
    done = bool(ends[-1].get("achieved")) if ends else all_done
    return {
        "mission": start.get("mission", mission.id),
        "strategy": start.get("strategy") or (ends[-1].get("strategy", "") if ends else ""),
        "robots": len(mission.robots),
        "seed": start.get("seed", 0),
        "achieved": done,
        "makespan": round(float(makespan), 6) if done else None,
        "wall_seconds": round(max(walls) - min(walls), 4) if walls else 0.0,
        "tasks": tasks,
        "messages": messages,
        "messages_total": sum(messages.values()),
        "killed": [{"robot": e["robot"], "at": e["t"]} for e in events
                   if e["kind"] == "robot_killed"],
        "reallocations": sum(1 for e in events if e["kind"] == "reassigned"),
        **losses(events),
    }


def _task(task_id: str, starts: list[Event], achieved: Event | None,
          endings: dict[str, Event]) -> dict:
    final = _achiever(starts, achieved) if achieved is not None else None
    attempts = [{"auction_id": e.get("auction_id", ""), "coalition": list(e.get("robots", [])),
                 "start": round(e["t"], 6),
                 "end": round(endings[e["auction_id"]]["t"], 6)
                 if e.get("auction_id") in endings else None,
                 "outcome": _outcome(endings.get(e.get("auction_id", "")))}
                for e in starts if e is not final]
    shown = final if final is not None else (starts[-1] if starts else None)
    out = {
        "id": task_id,
        "state": "achieved" if achieved is not None else "not achieved",
        "start": round(shown["t"], 6) if shown else None,
        "end": round(achieved["t"], 6) if achieved is not None else None,
        "coalition": list(shown["robots"]) if shown else [],
    }
    if attempts:
        out["attempts"] = attempts if final is not None else attempts[:-1]
        if not out["attempts"]:
            del out["attempts"]
    return out


def _achiever(starts: list[Event], achieved: Event) -> Event | None:
    """The start of the coalition that achieved the task: the last to start among those the
    world counted on it (any last start when the world named nobody)."""
    working = set(achieved.get("robots") or ())
    for e in reversed(starts):
        if not working or working & set(e.get("robots", ())):
            return e
    return starts[-1] if starts else None


def _outcome(end: Event | None) -> str:
    if end is None:
        return "replaced"  # a newer coalition took over without an end of this one logged
    if end["kind"] == "task_stalled":
        return f"gave up: {end.get('reason', '')}"
    return f"interrupted: {end.get('reason', '')}"

"""The summary of a real run (`muster up`): `muster sim`'s keys, plus processes and kills.

The body comes from the monitor's event log through `monitor.summary.summarize(events,
mission)`; when that is not available (or the log is missing) it is computed here from the same
event records, with the message counts the launcher heard itself. The launcher's own
observations then win where they are ground truth: `achieved`, `makespan` and each task's `end`
come from the world's task events (the mission must complete even with the monitor dead, and
the monitor's times are its estimates at receipt), `wall_seconds`
from the launcher's clock, and `killed` from the kills it applied, each with `detection_ms`
(SIGKILL to the death seen by the launcher's liveliness watch) and `reassign_ms` (SIGKILL to
the freed task's new coalition).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from missions.model import Mission
from missions.optional import mission_achieved
from monitor.events import Event

from .rundir import ProcInfo


@dataclass
class KillRecord:
    """One `--kill ROBOT@SECONDS` as applied."""

    robot: str
    at: float  # sim time asked for
    t: float = -1.0  # sim time it was applied
    wall: float = 0.0  # wall time (unix s) of the SIGKILL
    pid: int = 0
    tasks: set[str] = field(default_factory=set)  # unachieved tasks it was committed to
    detected_wall: float | None = None
    reassigned_wall: float | None = None
    reassigned_task: str = ""

    @property
    def done(self) -> bool:
        return self.t >= 0

    def to_json(self) -> dict[str, Any]:
        def ms(w: float | None) -> float | None:
            return round((w - self.wall) * 1000.0, 1) if w is not None else None
        return {"robot": self.robot, "at": round(self.t, 6), "requested_at": self.at,
                "pid": self.pid, "wall": round(self.wall, 6), "tasks": sorted(self.tasks),
                "detection_ms": ms(self.detected_wall), "reassign_ms": ms(self.reassigned_wall),
                "reassigned_task": self.reassigned_task or None}


def summarize_events(events: list[Event], mission: Mission) -> dict[str, Any]:
    """A summary body from event records alone (what monitor.summary provides, when it is
    missing): tasks with their first start, end and coalition, reallocations, kills."""
    starts: dict[str, Event] = {}
    ends: dict[str, float] = {}
    for ev in events:
        if ev["kind"] == "task_started":
            starts.setdefault(ev["task"], ev)
        elif ev["kind"] == "task_achieved":
            ends.setdefault(ev["task"], float(ev["t"]))
    tasks = []
    for t in mission.tasks:
        st = starts.get(t.id)
        tasks.append({"id": t.id, "state": "achieved" if t.id in ends else "not achieved",
                      "start": round(float(st["t"]), 6) if st else None,
                      "end": round(ends[t.id], 6) if t.id in ends else None,
                      "coalition": list(st.get("robots", [])) if st else []})
    return {"mission": mission.id, "robots": len(mission.robots),
            "achieved": len(ends) == len(mission.tasks),
            "makespan": round(max(ends.values(), default=0.0), 6)
            if len(ends) == len(mission.tasks) else None, "tasks": tasks,
            "messages": {}, "messages_total": 0,
            "killed": [{"robot": e["robot"], "at": e["t"]} for e in events
                       if e["kind"] == "robot_killed"],
            "reallocations": sum(1 for e in events if e["kind"] == "reassigned")}


def base_summary(events: list[Event], mission: Mission) -> dict[str, Any]:
    """monitor.summary.summarize when the monitor provides it, else summarize_events."""
    try:
        from monitor.summary import summarize  # the monitor's own reading of its log
    except ImportError:
        return summarize_events(events, mission)
    return dict(summarize(events, mission))


def reassign_from_log(events: list[Event], kill: KillRecord) -> float | None:
    """Wall time of the first `reassigned` event for one of the kill's tasks, if the log
    stamps wall times."""
    for ev in events:
        if ev["kind"] == "reassigned" and ev.get("task") in kill.tasks \
                and float(ev["t"]) >= kill.t and isinstance(ev.get("wall"), (int, float)) \
                and ev["wall"] >= kill.wall:
            return float(ev["wall"])
    return None


def run_summary(events: list[Event], mission: Mission, *, strategy: str, seed: int,
                achieved: dict[str, float], wall_seconds: float,
                messages: Mapping[str, int], kills: list[KillRecord],
                processes: list[ProcInfo],
                started: Mapping[str, tuple[float, tuple[str, ...]]] | None = None
                ) -> dict[str, Any]:
    """The final summary: the event log's reading overridden by the launcher's own facts
    (`started`: the world's first report of work per task, for what the log missed)."""
    s = base_summary(events, mission)
    s.update(mission=mission.id, strategy=strategy, robots=len(mission.robots), seed=seed)
    s["achieved"] = mission_achieved(mission, achieved)  # (optional tasks may be skipped)
    s["makespan"] = round(max(achieved.values(), default=0.0), 6) if s["achieved"] else None
    s["wall_seconds"] = round(wall_seconds, 4)
    by_id = {t["id"]: t for t in s.get("tasks", []) if isinstance(t, dict) and "id" in t}
    for tid, t_end in achieved.items():  # the world's own stamps (also what a log missed)
        task = by_id.get(tid)
        if task is not None:
            task["state"], task["end"] = "achieved", round(t_end, 6)
    for tid, (t_start, robots) in (started or {}).items():  # the monitor was down then
        task = by_id.get(tid)
        if task is not None and task.get("start") is None:
            task["start"] = round(t_start, 6)
        if task is not None and not task.get("coalition"):
            task["coalition"] = list(robots)
    if not s.get("messages"):
        s["messages"] = dict(sorted(messages.items()))
        s["messages_total"] = sum(messages.values())
    for k in kills:
        if k.reassigned_wall is None:
            k.reassigned_wall = reassign_from_log(events, k)
    s["killed"] = [k.to_json() for k in kills if k.done]
    s["processes"] = [{"name": p.name, "role": p.role, "pid": p.pid, "revived": p.revived}
                      for p in processes]
    return s

"""Task states as the world sees them, and the events it publishes (docs/protocol.md `task/<id>`).

The world's view of a task is a small state machine, kept here as data. Each transition publishes
one `TaskEvent` whose state is the table's value; `achieved` is terminal, so it is published
exactly once. Between transitions an `active` task publishes `progress` when the set of robots
working on it changed (at most ROBOTS_HZ times per sim second) or its progress moved by
PROGRESS_STEP (at most once per PROGRESS_PERIOD). Every agent hears every task's events, and
only the members of a task read its progress (their stall watch): at 30 robots task events were
a third of what each agent received, most of them progress.
The per-type physics (what "done", "working", "blocked" mean) lives in `world.task_physics`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from missions.model import Mission
from protocol.messages import TaskBelief, TaskEvent

from .bodies import RobotBody
from .space import Bodies
from .task_physics import Reading, tracker_for

STATES = ("pending", "active", "blocked", "interrupted", "achieved")
# (from, to) -> TaskEvent.state published on that transition.
TRANSITIONS: dict[tuple[str, str], str] = {
    ("pending", "active"): "started",
    ("active", "blocked"): "blocked",
    ("blocked", "active"): "progress",
    ("active", "interrupted"): "interrupted",
    ("interrupted", "active"): "progress",
    ("pending", "achieved"): "achieved",
    ("active", "achieved"): "achieved",
    ("blocked", "achieved"): "achieved",
    ("interrupted", "achieved"): "achieved",
}
ROBOTS_HZ = 2.0
PROGRESS_PERIOD = 1.0  # sim s
PROGRESS_STEP = 0.1  # a change of progress this large is worth an event


@dataclass(eq=False, slots=True)
class _Entry:
    state: str = "pending"
    last_event: str = ""
    last_emit: float = -1e9
    progress: float = 0.0
    robots: tuple[str, ...] = ()
    reqno: int = 0
    start: float = -1.0
    end: float = -1.0


class TaskBook:
    """All tasks of a mission: reads their physics, applies the state table, queues events."""

    def __init__(self, mission: Mission, bodies: Bodies, duration_scale: dict[str, float]):
        self.mission = mission
        self.bodies = bodies
        self.trackers = {t.id: tracker_for(t, mission, bodies, duration_scale.get(t.id, 1.0))
                         for t in mission.tasks}
        self.entries = {t.id: _Entry() for t in mission.tasks}
        self.events: list[TaskEvent] = []
        # Push and carry tasks watch one object: its row in the sim's body table (robots, boxes,
        # items) and its target zone, so a pending task nobody works on costs one vector test.
        row = {bid: len(bodies.robots) + k for k, bid in enumerate(bodies.boxes)}
        row.update({iid: len(bodies.robots) + len(bodies.boxes) + k
                    for k, iid in enumerate(bodies.items)})
        watched = [t for t in mission.tasks if t.type in ("push", "carry")]
        self._watch_ids = [t.id for t in watched]
        self._watch_rows = np.array([row[t.object] for t in watched], dtype=np.intp)
        self._watch_zone = np.array([[*_rect(mission, t.target)] for t in watched]).reshape(-1, 4)
        self._carried_by: dict[str, list[str]] = {}  # item id -> carry tasks of it
        for t in watched:
            if t.type == "carry":
                self._carried_by.setdefault(t.object, []).append(t.id)

    def achieved(self, task_id: str) -> bool:
        return self.entries[task_id].state == "achieved"

    def update(self, t: float, dt: float, data: np.ndarray) -> None:
        """Read every open task's physics (dt sim seconds since the last update).

        data: the sim's body table (x, y, ... per robot, box, item) from its last read.
        """
        workers: dict[str, list[RobotBody]] = {}
        for rb in self.bodies.robots.values():
            if rb.task in self.entries:
                workers.setdefault(rb.task, []).append(rb)
        stirred = self._stirred(data)
        for task in self.mission.tasks:
            e = self.entries[task.id]
            if e.state == "achieved":
                continue
            ws = workers.get(task.id, [])
            if e.state == "pending" and not ws and task.id not in stirred:
                continue  # nobody on it and its object untouched: nothing can have changed
            r = self.trackers[task.id].read(t, dt, ws)
            self._advance(task.id, e, r, tuple(rb.id for rb in ws), t)

    def _advance(self, tid: str, e: _Entry, r: Reading, robots: tuple[str, ...], t: float) -> None:
        deps_met = all(self.achieved(d) for d in self.mission.task_by_id[tid].deps)
        if r.done and deps_met:
            to = "achieved"
        elif r.blocked:
            to = "blocked"
        elif r.lost and e.state == "active":
            to = "interrupted"
        elif r.working:
            to = "active"
        else:
            to = e.state
        if to != e.state and (e.state, to) not in TRANSITIONS:
            self._move(tid, e, "active", r, robots, t)  # e.g. pending -> blocked goes via started
        if to != e.state:
            self._move(tid, e, to, r, robots, t)
        elif to == "blocked" and r.blocked != e.reqno:
            self._emit(tid, e, "blocked", r, robots, t)
        elif to == "active" and (
                (robots != e.robots and t - e.last_emit >= 1.0 / ROBOTS_HZ)
                or (abs(r.progress - e.progress) >= PROGRESS_STEP
                    and t - e.last_emit >= PROGRESS_PERIOD)):
            self._emit(tid, e, "progress", r, robots, t)

    def _move(self, tid: str, e: _Entry, to: str, r: Reading, robots: tuple[str, ...],
              t: float) -> None:
        event = TRANSITIONS[(e.state, to)]
        e.state = to
        if event == "started" or (to == "achieved" and e.start < 0):
            e.start = t
        if to == "achieved":
            e.end = t
        self._emit(tid, e, event, r, robots, t)

    def _emit(self, tid: str, e: _Entry, state: str, r: Reading, robots: tuple[str, ...],
              t: float) -> None:
        done = state == "achieved"
        progress = 1.0 if done else min(1.0, max(0.0, r.progress))
        e.last_event, e.last_emit, e.progress, e.robots = state, t, progress, robots
        e.reqno = r.blocked if state == "blocked" else 0
        self.events.append(TaskEvent(
            task=tid, state=state, progress=progress,
            remaining=0.0 if done else max(0.0, r.remaining), robots=robots,
            reqno=e.reqno, detail=r.detail if state in ("blocked", "interrupted") else ""))

    def _stirred(self, data: np.ndarray) -> set[str]:
        """Watched tasks whose object lies in its zone or is held (may change without workers)."""
        if not self._watch_ids:
            return set()
        xy = data[self._watch_rows, :2]
        z = self._watch_zone
        inside = ((z[:, 0] <= xy[:, 0]) & (xy[:, 0] <= z[:, 2])
                  & (z[:, 1] <= xy[:, 1]) & (xy[:, 1] <= z[:, 3]))
        out = {self._watch_ids[k] for k in np.nonzero(inside)[0].tolist()}
        for iid, tids in self._carried_by.items():
            if self.bodies.items[iid].held_by:
                out.update(tids)
        return out

    def drain(self) -> list[TaskEvent]:
        out, self.events = self.events, []
        return out

    def beliefs(self) -> tuple[TaskBelief, ...]:
        """The world's task states for a `Snapshot` (state = last event published, or pending)."""
        return tuple(TaskBelief(task=tid, state=e.last_event or "pending", start=e.start,
                                end=e.end, reqno=e.reqno)
                     for tid, e in self.entries.items())


def _rect(mission: Mission, zone_id: str) -> tuple[float, float, float, float]:
    r = mission.arena.zone(zone_id).rect
    return (r.xmin, r.ymin, r.xmax, r.ymax)

"""The reducer's picture as data: a `Snapshot` (what `snapshot/monitor` answers) and plain
data (`muster status --json`). Read only from the reducer's public state and queries.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from protocol.messages import Member, Snapshot, TaskBelief

if TYPE_CHECKING:
    from .state import MissionState


def as_snapshot(state: MissionState, node: str = "monitor") -> Snapshot:
    """`state` as a monitor's `Snapshot`: each task's display state and newest live
    coalition, the robots and nodes it believes alive, each robot's last status."""
    tasks = []
    for tid, ti in state.tasks.items():
        live = state.coalitions_of(tid)
        c = live[-1] if live else None
        members = tuple(Member(robot=r, role=max(0, c.roles.get(r, 0)), cost=0.0)
                        for r in sorted(c.members)) if c else ()
        tasks.append(TaskBelief(task=tid, state=state.task_state(tid),
                                auction_id=c.auction_id if c else "", coalition=members,
                                start=ti.start if ti.start is not None else -1.0,
                                end=ti.end if ti.end is not None else -1.0))
    alive = sorted({r for r, ri in state.robots.items() if ri.alive} | state.nodes)
    return Snapshot(node=node, role="monitor", time=state.sim_time, tasks=tuple(tasks),
                    alive=tuple(alive), status=tuple(state.statuses[r]
                                                     for r in sorted(state.statuses)))


def as_json(state: MissionState) -> dict:
    """`state` as plain data: tasks, robots, coalitions, message counts and rates, the feed."""
    return {
        "mission": state.mission.id,
        "sim_time": round(state.sim_time, 3),
        "achieved": state.achieved,
        "total": len(state.tasks),
        "tasks": [{"id": tid, "state": state.task_state(tid), "type": ti.type,
                   "coalition": sorted(state.coalitions_of(tid)[-1].members)
                   if state.coalitions_of(tid) else [],
                   "waits_on": list(state.waits_on(tid)), "progress": round(ti.progress, 3),
                   "start": ti.start, "end": ti.end} for tid, ti in state.tasks.items()],
        "robots": [{"id": r.id, "type": r.type, "alive": r.alive, "x": round(r.x, 3),
                    "y": round(r.y, 3), "battery": round(r.battery, 2), "state": r.state,
                    "task": r.task, "role": r.role, "capabilities": list(r.capabilities)}
                   for r in state.robots.values()],
        "coalitions": [{"task": c.task, "auction_id": c.auction_id, "leader": c.leader,
                        "members": sorted(c.members), "ready": sorted(c.ready),
                        "state": "working" if c.executing else "forming"}
                       for c in state.coalitions],
        "messages": dict(sorted(state.messages.items())),
        "rates": {k: round(v, 3) for k, v in state.rates().items()},
        "rejected": dict(sorted(state.rejected.items())),
        "reallocations": state.observer.reallocations,
        "feed": [{"t": f.t, "kind": f.kind, "text": f.text, "flag": f.flag}
                 for f in state.feed],
    }

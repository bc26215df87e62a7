"""What the run's Gantt chart shows, as plain data read from the event log (`monitor.gantt`
draws it): each robot's bars, the run's end, the stalls, the hand-overs of freed tasks and the
marks (kills, deaths seen, revives, give-ups).

A robot's time on a coalition is one or two bars: *forming* from the award that made it a member
to the moment it works (the coalition's task_started, or its own ready join when it was recruited
into a coalition already at work), then *executing* to the coalition's end. Both stop early at
the robot's death, its leave, a disbanding leave, the task's achievement, or its next award
(a robot is in one coalition at a time), so a bar never outlives the robot's part in it.
"""

from __future__ import annotations

from dataclasses import dataclass

from .events import Event
from .metrics import Interval, intervals
from .observer import DISBANDING

# Records stamped at the very moment a freed task was freed (a death, a leave, an interruption)
# share its `freed_at` exactly; the tolerance only absorbs the 6-digit rounding of `t`.
_SAME_T = 1e-6
_PROGRESS = ("task_started", "task_achieved")
_ENDINGS = ("robot_dead", "robot_killed", "leave", "task_achieved", "award")


@dataclass(frozen=True)
class Bar:
    """One stretch of one robot on one coalition."""

    robot: str
    task: str
    auction_id: str  # the coalition's id (its first auction)
    team: tuple[str, ...]  # the coalition's members as this robot joined it
    start: float
    end: float
    executing: bool  # False: forming (awarded, not at work yet)
    outcome: str  # achieved | interrupted | running | left (the robot's part ended first) | ""


@dataclass(frozen=True)
class Mark:
    robot: str
    t: float
    kind: str  # killed | dead | revived | gave_up
    task: str = ""


@dataclass(frozen=True)
class Handover:
    """A `reassigned` record: the task freed at `src_t` (by `src`, when the log says who) was
    taken over by `dst`, whose bar on it begins at `dst_t`."""

    task: str
    src: str | None
    src_t: float
    dst: str
    dst_t: float


@dataclass(frozen=True)
class Timeline:
    end: float
    reason: str  # the run_end's reason ("" without one)
    bars: tuple[Bar, ...]
    marks: tuple[Mark, ...]
    handovers: tuple[Handover, ...]
    stalls: tuple[tuple[float, float], ...]


def run_end_time(events: list[Event]) -> float:
    """The end of the run: the last run_end's t, else the latest record's."""
    ends = [e["t"] for e in events if e["kind"] == "run_end"]
    return ends[-1] if ends else max((e["t"] for e in events), default=0.0)


def stall_spans(events: list[Event], bound: float, end: float) -> list[tuple[float, float]]:
    """Spans of at least `bound` sim s in which no task started or was achieved, between the
    run's start and `end`: what `muster up` would call stalled (the log holds no task progress,
    so a single task advancing for longer than the bound shows as a stall too). bound <= 0: none.
    """
    if bound <= 0:
        return []
    start = next((e["t"] for e in events if e["kind"] == "run_start"), 0.0)
    moments = sorted({e["t"] for e in events if e["kind"] in _PROGRESS and start < e["t"] < end})
    points = [start, *moments, end]
    return [(a, b) for a, b in zip(points, points[1:]) if b - a >= bound]


def timeline(events: list[Event], stall_bound: float = 0.0) -> Timeline:
    """Everything the Gantt chart draws, up to the run's end (later records, such as the losses
    of the shutdown, are left out)."""
    end = run_end_time(events)
    during = [e for e in events if e["t"] <= end]
    bars = _bars(during, end)
    reason = next((str(e.get("reason", "")) for e in reversed(events) if e["kind"] == "run_end"),
                  "")
    return Timeline(end, reason, tuple(bars), tuple(_marks(during)),
                    tuple(_handovers(during, bars)),
                    tuple(stall_spans(events, stall_bound, end)))


@dataclass(frozen=True)
class _Member:
    coalition: str
    robot: str
    task: str
    since: float
    team: tuple[str, ...]


def _memberships(events: list[Event]) -> list[_Member]:
    """Each (coalition, robot) from the first award naming the robot; a recruit award (with
    `coalition`) adds its new members to the coalition it grows."""
    seen: dict[tuple[str, str], _Member] = {}
    for e in events:
        if e["kind"] != "award":
            continue
        cid = e.get("coalition") or e["auction_id"]
        for r in e.get("members", ()):
            seen.setdefault((cid, r), _Member(cid, r, e["task"], e["t"],
                                              tuple(sorted(e["members"]))))
    return list(seen.values())


def _stop(endings: list[Event], m: _Member, end: float) -> float:
    """When the robot's part in the coalition ended at the latest (see the module docstring);
    `endings`: the log's records of the kinds that can end it (_ENDINGS)."""
    t0 = m.since
    for e in endings:
        if e["t"] < t0:
            continue
        k = e["kind"]
        if (k in ("robot_dead", "robot_killed") and e["robot"] == m.robot) \
                or (k == "leave" and e["auction_id"] == m.coalition
                    and (e["robot"] == m.robot or e.get("reason") in DISBANDING)) \
                or (k == "task_achieved" and e["task"] == m.task) \
                or (k == "award" and e["t"] > t0 and m.robot in e.get("members", ())
                    and (e.get("coalition") or e["auction_id"]) != m.coalition):
            return min(e["t"], end)
    return end


def _bars(events: list[Event], end: float) -> list[Bar]:
    by_id: dict[str, list[Interval]] = {}
    for iv in intervals(events):
        by_id.setdefault(iv.auction_id, []).append(iv)
    endings = [e for e in events if e["kind"] in _ENDINGS]
    out: list[Bar] = []
    covered: set[tuple[str, str]] = set()
    for m in _memberships(events):
        stop = _stop(endings, m, end)
        iv = next((i for i in by_id.get(m.coalition, []) if i.end >= m.since), None)
        if iv is None:
            if stop > m.since:
                out.append(Bar(m.robot, m.task, m.coalition, m.team, m.since, stop, False, ""))
            continue
        covered.add((iv.auction_id, m.robot))
        at_work = iv.start if m.robot in iv.robots else _ready(events, m, stop)
        at_work = max(at_work, iv.start)
        if m.since < min(at_work, stop):
            out.append(Bar(m.robot, m.task, m.coalition, m.team, m.since, min(at_work, stop),
                           False, ""))
        last = min(iv.end, stop, end)
        if at_work <= last and at_work < stop:
            team = iv.robots if m.robot in iv.robots else m.team
            out.append(Bar(m.robot, m.task, m.coalition, tuple(team), at_work, last, True,
                           iv.outcome if last >= min(iv.end, end) else "left"))
    for ivs in by_id.values():
        for iv in ivs:  # coalitions the log has no award of (e.g. rebuilt by a restarted monitor)
            for r in iv.robots:
                if (iv.auction_id, r) not in covered:
                    m = _Member(iv.auction_id, r, iv.task, iv.start, iv.robots)
                    last = min(iv.end, _stop(endings, m, end))
                    out.append(Bar(r, iv.task, iv.auction_id, iv.robots, iv.start, last, True,
                                   iv.outcome if last >= min(iv.end, end) else "left"))
    return sorted(out, key=lambda b: (b.start, b.robot))


def _ready(events: list[Event], m: _Member, stop: float) -> float:
    """A recruit's first ready join after its award: it works from then on (`stop` if none)."""
    return next((e["t"] for e in events if e["kind"] == "join" and e["t"] >= m.since
                 and e["auction_id"] == m.coalition and e["robot"] == m.robot
                 and e.get("ready")), stop)


def _marks(events: list[Event]) -> list[Mark]:
    out: list[Mark] = []
    gone: set[str] = set()
    for e in events:
        k = e["kind"]
        if k == "robot_killed":
            out.append(Mark(e["robot"], e["t"], "killed"))
            gone.add(e["robot"])
        elif k == "robot_dead":
            out.append(Mark(e["robot"], e["t"], "dead"))
            gone.add(e["robot"])
        elif k == "robot_alive" and e["robot"] in gone:
            out.append(Mark(e["robot"], e["t"], "revived"))
            gone.discard(e["robot"])
        elif k == "task_stalled" and e.get("robot"):
            out.append(Mark(e["robot"], e["t"], "gave_up", e.get("task", "")))
    return out


def _handovers(events: list[Event], bars: list[Bar]) -> list[Handover]:
    out: list[Handover] = []
    for e in events:
        if e["kind"] != "reassigned" or not e.get("robots"):
            continue
        freed = float(e.get("freed_at", e["t"]))
        src = _freed_by(events, e["task"], freed)
        takers = [r for r in e["robots"] if r != src] or list(e["robots"])
        firsts = {}
        for b in bars:  # each taker's first bar on the task since it was freed
            if b.task == e["task"] and b.robot in takers and b.start >= freed - _SAME_T:
                firsts.setdefault(b.robot, b.start)
        dst = next((r for r in takers if r in firsts), takers[0])
        out.append(Handover(e["task"], src, freed, dst, firsts.get(dst, e["t"])))
    return out


def _freed_by(events: list[Event], task: str, t: float) -> str | None:
    """The robot whose death, leave or interrupted coalition freed `task` at `t`."""
    for e in events:
        if abs(e["t"] - t) > _SAME_T:
            continue
        if e["kind"] == "robot_dead":
            return e["robot"]
        if e["kind"] == "leave" and e.get("task") == task:
            return e["robot"]
        if e["kind"] == "task_interrupted" and e.get("task") == task and e.get("robots"):
            return e["robots"][0]
    return None

"""What `muster report` computes from an event log beyond the summary (docs/architecture.md
§7): robot tracks and path lengths, messages per task by type, execution intervals (the Gantt
chart's bars), and for each death the time to detect it and to reassign the work it freed.

Times are sim seconds (`t`); where records carry wall stamps (real runs), latencies are also
given in wall seconds, which is what a person waiting for the recovery experiences.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .events import Event

Track = list[tuple[float, float, float]]  # (t, x, y)


def tracks(events: list[Event]) -> dict[str, Track]:
    """Each robot's `pose` samples, in log order."""
    out: dict[str, Track] = {}
    for e in events:
        if e["kind"] == "pose":
            out.setdefault(e["robot"], []).append((e["t"], float(e["x"]), float(e["y"])))
    return out


def path_lengths(tr: dict[str, Track]) -> dict[str, float]:
    """Metres driven per robot: the polyline through its pose samples (a lower bound; samples
    are at least observer.POSE_MIN_DIST apart)."""
    return {r: round(sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(pts, pts[1:])), 3)
            for r, pts in sorted(tr.items())}


def messages_per_task(events: list[Event]) -> dict[str, dict[str, int]]:
    """{task: {message type: count}} from the last `messages` record."""
    last = next((e for e in reversed(events) if e["kind"] == "messages"), None)
    return {k: dict(v) for k, v in sorted((last or {}).get("by_task", {}).items())}


@dataclass(frozen=True)
class Interval:
    """A coalition's time on a task: forming (award to start) and executing (start to end)."""

    task: str
    auction_id: str
    robots: tuple[str, ...]
    awarded: float | None
    start: float
    end: float
    outcome: str  # "achieved" | "interrupted" | "running" (still on it when the log ends)


def intervals(events: list[Event]) -> list[Interval]:
    """Execution intervals, from task_started to the matching task_interrupted/task_achieved."""
    awarded: dict[str, float] = {}
    open_: dict[tuple[str, str], Event] = {}
    out: list[Interval] = []

    def close(key: tuple[str, str], t: float, outcome: str) -> None:
        st = open_.pop(key)
        out.append(Interval(key[0], key[1], tuple(st["robots"]), awarded.get(key[1]),
                            st["t"], t, outcome))

    for e in events:
        k = e["kind"]
        if k == "award":
            awarded.setdefault(e["auction_id"], e["t"])
        elif k == "task_started":
            open_[(e["task"], e["auction_id"])] = e
        elif k == "task_interrupted" and (e["task"], e["auction_id"]) in open_:
            close((e["task"], e["auction_id"]), e["t"], "interrupted")
        elif k == "task_achieved":
            for key in [key for key in open_ if key[0] == e["task"]]:
                close(key, e["t"], "achieved")
    end = events[-1]["t"] if events else 0.0
    for key in list(open_):
        close(key, end, "running")
    return sorted(out, key=lambda i: (i.start, i.task))


@dataclass(frozen=True)
class Recovery:
    """One robot's death and what followed."""

    robot: str
    killed_t: float | None  # fault injected (robot_killed), when the log has it
    dead_t: float | None  # death observed (robot_dead)
    detection_s: float | None  # killed -> dead: wall seconds when stamped, else sim seconds
    reassigned: tuple[str, ...]  # tasks it held that got a new coalition
    reassign_s: float | None  # killed (or dead) -> first reassignment, same clock rule
    clock: str  # "wall" or "sim": which clock the latencies are on


def recoveries(events: list[Event]) -> list[Recovery]:
    """For each killed or dead robot: detection and reassignment latencies (link cuts, which
    are not deaths, are left out: see `losses`)."""
    out: list[Recovery] = []
    robots = []
    cut = {(c["robot"], c["lost"]) for c in losses(events)["link_cuts"]}
    end = next((i for i, e in enumerate(events) if e["kind"] == "run_end"), len(events))
    events = [e for e in events[:end] if not (e["kind"] == "robot_dead"
                                              and (e["robot"], e["t"]) in cut)]
    for e in events:
        if e["kind"] in ("robot_killed", "robot_dead") and e["robot"] not in robots:
            robots.append(e["robot"])
    for robot in robots:
        killed = next((e for e in events if e["kind"] == "robot_killed" and e["robot"] == robot),
                      None)
        after = killed["t"] if killed else -math.inf
        dead = next((e for e in events if e["kind"] == "robot_dead" and e["robot"] == robot
                     and e["t"] >= after), None)
        origin = killed or dead
        held = _held_tasks(events, robot, dead)
        again = [e for e in events if e["kind"] == "reassigned" and e["task"] in held
                 and e["t"] >= origin["t"]]
        walls = all("wall" in x for x in (origin, dead, *again[:1]) if x is not None)
        key = "wall" if walls else "t"
        det = dead[key] - killed[key] if killed and dead else None
        re = again[0][key] - origin[key] if again else None
        out.append(Recovery(robot, killed["t"] if killed else None, dead["t"] if dead else None,
                            _r(det), tuple(sorted({e["task"] for e in again})), _r(re),
                            "wall" if walls else "sim"))
    return out


def _held_tasks(events: list[Event], robot: str, until: Event | None) -> set[str]:
    """Unachieved tasks whose coalition had `robot` (award membership) when it died: the log's
    records before its death record (`until`; all of them when it has none)."""
    held: dict[str, str] = {}  # auction id -> task
    done: set[str] = set()
    for e in events:
        if e is until:
            break
        k = e["kind"]
        if k == "award" and robot in e["members"]:
            held[e["auction_id"]] = e["task"]
        elif k == "leave" and e["robot"] == robot:
            held.pop(e["auction_id"], None)
        elif k == "task_achieved":
            done.add(e["task"])
    return {t for t in held.values() if t not in done}


def _r(x: float | None) -> float | None:
    return None if x is None else round(x, 4)


def losses(events: list[Event]) -> dict:
    """Deaths and link cuts: a loss after a kill, or with no return, is a death; a loss the
    robot came back from without a kill (a cut of its link, a frozen process that thawed) is
    not. Losses after the run's end (the shutdown) are neither."""
    deaths, cuts = [], []
    killed: set[str] = set()
    lost: dict[str, float] = {}  # robot -> when it was lost without a kill
    for e in events:
        kind = e["kind"]
        if kind == "run_end":
            break
        if kind == "robot_killed":
            killed.add(e["robot"])
        elif kind == "robot_dead":
            r = e["robot"]
            if r in killed:
                deaths.append({"robot": r, "at": e["t"], "killed": True})
            else:
                lost.setdefault(r, e["t"])
        elif kind == "robot_alive":
            r = e["robot"]
            killed.discard(r)  # revived: a later loss is judged afresh
            if r in lost:
                cuts.append({"robot": r, "lost": lost.pop(r), "back": e["t"]})
    deaths += [{"robot": r, "at": t, "killed": False} for r, t in lost.items()]
    return {"deaths": sorted(deaths, key=lambda d: (d["at"], d["robot"])), "link_cuts": cuts}


ObjectTrack = list[tuple[float, float, float, float]]  # (t, x, y, theta)


def object_tracks(events: list[Event]) -> dict[str, ObjectTrack]:
    """Each box's and item's `object` samples, in log order (real runs only: `muster sim` logs
    have none)."""
    out: dict[str, ObjectTrack] = {}
    for e in events:
        if e["kind"] == "object":
            out.setdefault(e["id"], []).append((e["t"], float(e["x"]), float(e["y"]),
                                                float(e.get("theta", 0.0))))
    return out


def death_spots(events: list[Event], starts: Mapping[str, tuple[float, float]] | None = None
                ) -> list[tuple[str, float, float]]:
    """(robot, x, y) where each dead robot was last seen before it died: its last pose at or
    before its kill (when the log has one), else its death; its start pose in `starts` when it
    never moved. Deaths as `losses` counts them (no link cuts, none after the run's end)."""
    out = []
    for d in losses(events)["deaths"]:
        robot = d["robot"]
        kills = [e["t"] for e in events if e["kind"] == "robot_killed" and e["robot"] == robot
                 and e["t"] <= d["at"]]
        until = kills[-1] if kills else d["at"]
        last = None
        for e in events:
            if e["kind"] == "pose" and e["robot"] == robot and e["t"] <= until:
                last = (float(e["x"]), float(e["y"]))
        last = last or (starts or {}).get(robot)
        if last is not None:
            out.append((robot, *last))
    return out

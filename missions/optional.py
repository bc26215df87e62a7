"""Optional tasks (RETIRE §3.4: bingo games, reminders, recharges): when one can no longer
happen, what a run earned, and when a run is over. One home for the rules that the robots'
classifier, `muster sim`, the monitor and `muster solve`'s checker all apply (agent/, world/ and
monitor/ may not import each other; each imports missions/).

An optional task is *closed* (skipped for good) once it is neither achieved nor started and
- its window cannot hold it any more: now + its execution time (by the slowest capable robot,
  so that a robot never starts one it cannot finish) is past the window's latest end;
- a dependency of it is closed (it would wait forever), or
- the task it serves has started or is closed (a reminder after its game reminds nobody).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping

from .model import Mission, Task
from .timing import execution_time


def slowest_execution(mission: Mission, task: Task) -> float:
    """The nominal execution time of `task` by the slowest robot able to fill a role of it."""
    speeds = [mission.robot_types[r.type].speed for r in mission.robots
              if any(mission.robot_types[r.type].has_all(role.caps) for role in task.roles)]
    return execution_time(mission, task, min(speeds, default=1.0))


def too_late(mission: Mission, task: Task, now: float) -> bool:
    """Whether `task`'s window can no longer hold it when started at `now`."""
    return (task.window is not None
            and now + slowest_execution(mission, task) > task.window[1] + 1e-9)


def closed_tasks(mission: Mission, now: float, achieved: Collection[str],
                 started: Collection[str], closed: Collection[str] = ()) -> set[str]:
    """Every optional task that can no longer happen at `now` (the rules above), given the
    tasks achieved and started and those already known closed (closure is final)."""
    out = set(closed)
    changed = True
    while changed:  # (a closure can close dependents and servers: to a fixed point)
        changed = False
        for t in mission.tasks:
            if not t.optional or t.id in out or t.id in achieved or t.id in started:
                continue
            if (too_late(mission, t, now) or any(d in out for d in t.deps)
                    or (t.serves and (t.serves in started or t.serves in achieved
                                      or t.serves in out))):
                out.add(t.id)
                changed = True
    return out


def mission_over(mission: Mission, achieved: Collection[str], closed: Collection[str]) -> bool:
    """Every mandatory task achieved and every optional one achieved or closed."""
    return all(t.id in achieved or (t.optional and t.id in closed) for t in mission.tasks)


def mission_achieved(mission: Mission, achieved: Collection[str]) -> bool:
    """A mission is achieved when every task that is not optional is."""
    return all(t.id in achieved for t in mission.mandatory)


def earned(mission: Mission, done: Mapping[str, tuple[float, float]],
           busy: Callable[[str, float, float, str], bool] | None = None) -> float:
    """The value of the optional tasks done, from `done` = task -> (start, end): a task that
    serves another counts only when that one was done too, after it ended (and, when `busy`
    is given, when none of its parties was busy elsewhere during it: busy(party, start, end,
    task) says so)."""
    total = 0.0
    for t in mission.tasks:
        if not t.optional or not t.value or t.id not in done:
            continue
        if t.serves:
            if t.serves not in done or done[t.serves][0] < done[t.id][1] - 1e-6:
                continue
            s, e = done[t.serves]
            if busy is not None and any(busy(p, s, e, t.id) for p in t.parties):
                continue
        total += t.value
    return total

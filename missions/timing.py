"""How long a task takes, nominally, and how long it may go without progress: rules the robots,
the world of `muster sim`, the monitor and the launcher all apply (agent/, monitor/ and world/
may not import each other; each imports missions/).

- `execution_time`: from the synchronised start to achievement (DPTSS Table I's work part);
- `stall_bound`: how long a member may make no progress on a task before it gives the task up
  (agent.watchdog), which is also how long the live view waits before it marks a task stalled.
"""

from __future__ import annotations

from .model import Mission, Task, distance

PUSH_SPEED_FACTOR = 0.5  # a pushed box moves at about half the pushers' free speed
MIN_SPEED = 1e-6
STALL_AFTER = 20.0  # sim s: the fixed part of the give-up bound (CoreConfig.stall_after)
TRAVEL_ALLOWANCE = 1.5  # x the time the drive left takes at full speed


def push_way(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Metres a box travels from `a` to `b`: the world pushes it square on one face, along one
    axis at a time (docs/world.md), so the way is the sum of the two (a box lying square; the
    straight line under-estimated pushes by up to 41 %, and the plans counted on it)."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def work_distance(mission: Mission, task: Task) -> float:
    """Metres driven while executing the task itself (not counting the approach)."""
    if mission.zero_travel:
        return 0.0
    start, end = mission.task_start(task), mission.task_end(task)
    if task.type == "inspect":
        pts = task.points
        return sum(distance(pts[i], pts[i + 1]) for i in range(len(pts) - 1))
    if task.type == "push":
        return push_way(start, end)
    return distance(start, end)


def execution_time(mission: Mission, task: Task, speed: float) -> float:
    """Nominal time from the synchronised start to achievement, for a coalition whose slowest
    member drives at `speed`."""
    speed = max(speed, MIN_SPEED)
    d = work_distance(mission, task)
    if task.type == "push":
        return d / (speed * PUSH_SPEED_FACTOR)
    if task.type == "inspect":
        return d / speed + task.duration * len(task.points)
    if task.type == "dwell":
        return task.duration
    return d / speed + task.duration


def stall_bound(mission: Mission, task: Task, speed: float, stall_after: float = STALL_AFTER,
                drive: float = 0.0) -> float:
    """Sim seconds without progress after which a member (driving at `speed`) gives `task` up,
    when `drive` sim s of driving were left at the last progress: `stall_after`, plus twice the
    task's nominal execution time (a dwell holds still that long by design, a push takes the
    box's drive), plus TRAVEL_ALLOWANCE times the drive left."""
    return (stall_after + 2.0 * execution_time(mission, task, speed)
            + TRAVEL_ALLOWANCE * drive)

"""How long a task takes, nominally, and how long it may go without progress: rules the robots,
the world of `muster sim`, the monitor and the launcher all apply (agent/, monitor/ and world/
may not import each other; each imports missions/).

- `execution_time`: from the synchronised start to achievement (DPTSS Table I's work part);
- `stall_bound`: how long a member may make no progress on a task before it gives the task up
  (agent.watchdog), which is also how long the live view waits before it marks a task stalled.
"""

from __future__ import annotations

from .model import Mission, Task, distance

# How fast a pushed box moves, as a fraction of its slowest pusher's free speed, measured in
# the world (world/pushing.py) against this model. A lone pusher drives its box at 0.6 x its
# speed but eases in at the end of each axis and walks round the box to the next face: its
# pushes took 1.12-1.16 x the time at 0.5. Several pushers lose more, gathering in their slots
# behind the face and forming again after each turn: 1.44-1.69 x. With 0.5 for every push,
# `muster sim` (whose world follows this model) ran its pushes 1.5 x faster than `muster up`
# and made the coalitions' pushes look cheap to the plans (tests/sim/test_push_fidelity.py).
PUSH_SPEED_FACTOR = 0.44  # one pusher
TEAM_PUSH_SPEED_FACTOR = 0.33  # two pushers or more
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


def push_speed_factor(pushers: int) -> float:
    """The box's speed over its slowest pusher's, for `pushers` pushing it together."""
    return PUSH_SPEED_FACTOR if pushers <= 1 else TEAM_PUSH_SPEED_FACTOR


def execution_time(mission: Mission, task: Task, speed: float) -> float:
    """Nominal time from the synchronised start to achievement, for a coalition whose slowest
    member drives at `speed`."""
    speed = max(speed, MIN_SPEED)
    d = work_distance(mission, task)
    if task.type == "push":
        return d / (speed * push_speed_factor(task.reqno))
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

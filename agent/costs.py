"""Cost evaluation per task type (DPTSS §IV-D, Table I) and the consumable-resource cost (Alg. 2).

| task type | cost (Table I)                                                        |
|-----------|-----------------------------------------------------------------------|
| carry     | time to reach the item (locate/pick-up) + time to carry it to the zone |
| push      | time to reach the box + time to push it to the zone                   |
| inspect   | time to reach the first point + time to cover every point              |
| dwell     | time to reach the place + the dwell duration                           |
| recharge  | time to reach the charger + time to fill the battery                   |
| board     | time to reach the meeting point + time to ride to the zone             |

A robot busy with a task evaluates from its current task's end point and end time.
"""

from __future__ import annotations

from missions.model import Mission, Point, RobotType, Task, distance
from missions.timing import MIN_SPEED, execution_time, push_way, work_distance

SWITCH_PENALTY = 2.0  # seconds: a new assignment must beat the current one by this much
# seconds added to a robot's cost for a task it failed (overran its time limit, or gave it up
# stalled): the others get it first, and it still can when nobody else can.
FAILURE_PENALTY = 1e3
# The same for a strategy that ranks by a merit (higher is better: pso's and qlearn's
# capability over distance): a task it failed keeps this fraction of its merit, below every
# other task's and never 0.
FAILURE_MERIT = 1e-6


def travel_time(mission: Mission, rtype: RobotType, a: Point, b: Point) -> float:
    if mission.zero_travel:
        return 0.0
    return distance(a, b) / max(rtype.speed, MIN_SPEED)


def reach_time(mission: Mission, rtype: RobotType, pos: Point, free_at: float, now: float,
               task: Task) -> float:
    """Seconds from `now` until this robot could begin `task` (waiting for its current task to
    end, then driving to the task's start)."""
    return max(0.0, free_at - now) + travel_time(mission, rtype, pos, mission.task_start(task))


def task_cost(mission: Mission, rtype: RobotType, pos: Point, free_at: float, now: float,
              task: Task) -> float:
    """Table I cost: time to reach the task plus time to execute it."""
    return reach_time(mission, rtype, pos, free_at, now, task) + execution_time(mission, task,
                                                                               rtype.speed)


def energy_cost(mission: Mission, rtype: RobotType, pos: Point, task: Task) -> float:
    """Battery the task would consume: driving there and through it, plus work time."""
    b = rtype.battery
    if mission.zero_travel:
        drive = 0.0
    else:
        drive = distance(pos, mission.task_start(task)) + work_distance(mission, task)
    return b.move * drive + b.work * execution_time(mission, task, rtype.speed)

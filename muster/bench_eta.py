"""How long the long benchmarks will take, said before they start, from the sizes asked.

Estimates scale measurements made on a 2-core machine (the one the figures in docs/ come from):

- `bench quality`: j30 (480 instances of 30 activities) took 21 min with --jobs 2 since the
  first plan's genetic search (agent/sgs_ga.py), i.e. about 5.25 CPU s per instance; every
  4th j60 instance (120) took 12.6 CPU s each, so the cost per instance grows as
  (activities / 30) ** 1.25. Workers beyond the cores add nothing.
- `bench scale` and `bench failover`: one `muster up` run at --speed 5 took about 1 min up to
  30 robots, 3 min at 50, 11 min at 100 (interpolated between, growing as the square of the
  fleet beyond 100); the sim time a run covers takes 5 / speed as long at another speed.
- `bench survey`: one `muster sim` run of the 50-robot survey mission took 0.3 to 0.6 s
  (dptss, alliance, market), growing about as the square of the fleet.


- `bench team-size`: one `muster sim` run of a pick-up/delivery mission took about
  0.05 s + 0.7 ms per task and robot (20 tasks: 0.1 s with 2 robots, 0.36 s with 30; 80 tasks:
  0.64 s with 12, 1.8 s with 30); runs that miss their goal can take far longer.

They are rough by nature (a loaded machine is slower, a faster one quicker): the line is there
so that nobody starts an 11-minute benchmark thinking it takes one.
"""

from __future__ import annotations

import os

QUALITY_CPU_S_J30 = 5.25  # CPU s per j30 instance, over the whole suite
QUALITY_GROWTH = 1.25  # cost per instance ~ (activities / 30) ** this
UP_RUN_MIN = ((10, 1.0), (30, 1.0), (50, 3.0), (100, 11.0))  # robots -> wall min at speed 5
UP_RUN_SPEED = 5.0
SIM_RUN_S = 0.05  # wall s of one bench team-size run, fixed part ...
SIM_RUN_S_PER_TASK_ROBOT = 0.0007  # ... and per task and robot


def quality_minutes(instances: int, activities: int, jobs: int,
                    cores: int | None = None) -> float:
    """Wall minutes of `bench quality` over `instances` of `activities` each."""
    cores = cores or os.cpu_count() or 1
    per = QUALITY_CPU_S_J30 * (max(activities, 1) / 30.0) ** QUALITY_GROWTH
    return instances * per / max(1, min(jobs, cores)) / 60.0


def up_run_minutes(robots: int, speed: float = UP_RUN_SPEED) -> float:
    """Wall minutes of one `muster up` run of a generated mission of `robots` robots."""
    pts = UP_RUN_MIN
    if robots <= pts[0][0]:
        at5 = pts[0][1]
    elif robots >= pts[-1][0]:
        at5 = pts[-1][1] * (robots / pts[-1][0]) ** 2
    else:
        (n0, m0), (n1, m1) = next((a, b) for a, b in zip(pts, pts[1:]) if robots <= b[0])
        at5 = m0 + (m1 - m0) * (robots - n0) / (n1 - n0)
    return at5 * UP_RUN_SPEED / speed


def scale_minutes(sizes: list[int], speed: float) -> float:
    return sum(up_run_minutes(n, speed) for n in sizes)


def failover_minutes(robots: int, runs: int, speed: float) -> float:
    return runs * up_run_minutes(robots, speed)


SURVEY_RUN_S_50 = 0.6  # wall s of one muster sim run of the 50-robot survey mission


def survey_minutes(runs: int, robots: int, jobs: int, cores: int | None = None) -> float:
    """Wall minutes of `bench survey`: `runs` muster sim runs of `robots` robots."""
    cores = cores or os.cpu_count() or 1
    per = SURVEY_RUN_S_50 * (robots / 50.0) ** 2
    return runs * per / max(1, min(jobs, cores)) / 60.0


def team_size_minutes(sizes: list[int], runs_per_size: int, tasks: int, jobs: int,
                      cores: int | None = None) -> float:
    """Wall minutes of `bench team-size`: `runs_per_size` sim runs of `tasks` tasks at each
    team size."""
    cores = cores or os.cpu_count() or 1
    cpu = sum(runs_per_size * (SIM_RUN_S + SIM_RUN_S_PER_TASK_ROBOT * tasks * n) for n in sizes)
    return cpu / max(1, min(jobs, cores)) / 60.0


def about(minutes: float) -> str:
    """`N min`, rounded, at least 1."""
    return f"{max(1, round(minutes))} min"


def expected_line(minutes: float, how: str) -> str:
    """`expected duration: about N min (how)`."""
    return f"expected duration: about {about(minutes)} ({how})"

"""The retirement-home missions of RETIRE §4 (Table 1): users, robots, regions, UB1 optional
bingo games and UB2 optional recharges, in muster's task model. One sim second stands for one
minute. Seeded: user rooms' places and availability windows come from random.Random(seed).

Mapping (RETIRE §3.4): each user has one mandatory 30 min telepresence in their room inside
their availability window (party = the user); each game is an optional 60 min dwell in the games
room; for each (user, game) an optional 2 min reminder in the user's room inside their window,
value 1, serving the game (it must end before the game starts, counts only if the game is
played, and occupies the user during the game: the paper's participation x_ij); recharges are
optional, at the dock. Regions: one room per user, the games room, the dock, and the rest
hallways where the robots start.
"""

from __future__ import annotations

import random

from protocol.messages import Role

from .model import Arena, Battery, Charger, Mission, Robot, RobotType, Task
from .validate import check_mission

# scenario -> (users, robots, regions, UB1 games, UB2 recharges), RETIRE Table 1
SCENARIOS = {1: (3, 2, 8, 1, 1), 2: (7, 3, 12, 2, 2), 3: (10, 3, 15, 2, 3)}
DAY = 480.0  # minutes (sim seconds) of the schedule
BATTERY = Battery(capacity=120.0, move=0.5, work=0.6, idle=0.0, charge=2.0)


def retirement_mission(scenario: int, seed: int = 0) -> Mission:
    """Scenario 1, 2 or 3 of RETIRE Table 1 as a mission (KeyError for another)."""
    users, robots, regions, games, recharges = SCENARIOS[scenario]
    rng = random.Random(seed)
    spots = [(5.0 + 10.0 * (k % 5), 5.0 + 10.0 * (k // 5)) for k in range(regions)]
    rng.shuffle(spots)
    rooms, games_room, dock, halls = spots[:users], spots[users], spots[users + 1], \
        spots[users + 2:]
    role = (Role(caps=("assist",), count=1),)
    tasks: list[Task] = []
    windows = []
    for i in range(users):
        length = rng.choice((180.0, 240.0, 300.0))
        start = rng.choice([float(s) for s in range(0, int(DAY - length) + 1, 30)])
        windows.append((start, start + length))
        tasks.append(Task(f"tele-u{i + 1}", "dwell", role, location=rooms[i], duration=30.0,
                          window=windows[i], parties=(f"u{i + 1}",)))
    for j in range(games):
        tasks.append(Task(f"bingo-{j + 1}", "dwell", role, location=games_room, duration=60.0,
                          optional=True, window=(0.0, DAY)))
        for i in range(users):
            tasks.append(Task(f"remind-u{i + 1}-g{j + 1}", "dwell", role, location=rooms[i],
                              duration=2.0, window=windows[i], optional=True, value=1.0,
                              serves=f"bingo-{j + 1}", parties=(f"u{i + 1}",)))
    for k in range(recharges):
        tasks.append(Task(f"recharge-{k + 1}", "recharge", (Role(caps=(), count=1),),
                          target="dock", optional=True))
    rtype = RobotType("assistant", {"assist": 1.0}, speed=1.0, battery=BATTERY)
    fleet = tuple(Robot(f"r{k + 1}", "assistant", (*halls[k % len(halls)], 0.0))
                  for k in range(robots))
    arena = Arena(50.0, 10.0 * ((regions + 4) // 5), chargers=(Charger("dock", dock),))
    return check_mission(Mission(f"retirement-{scenario}", arena, {"assistant": rtype}, fleet,
                                 tuple(tasks), name=f"RETIRE scenario {scenario}",
                                 description=f"{users} users, {robots} robots, {regions} "
                                             f"regions (RETIRE Table 1)"))

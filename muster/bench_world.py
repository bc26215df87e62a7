"""`muster bench world`: physics throughput of the world without any messaging.

Steps a generated arena (robots of three types, boxes and items, a few obstacles, push and
carry tasks) while a scripted driver keeps every robot busy (pushers in pairs on boxes,
grippers fetching items, the rest travelling between random points), and reports the real-time
factor (sim seconds per wall second) and per-step wall time percentiles. Target (issue): at
least 10x real time for 100 robots and 200 objects on one core.
"""

from __future__ import annotations

import json
import math
import random
import statistics
import time
from pathlib import Path

import typer

from missions.model import (Arena, Box, Charger, Item, Mission, Rect, Robot, RobotType, Task,
                            Zone)
from protocol.messages import Command, Role

TYPES = {
    "pusher": RobotType("pusher", {"push": 1.0}, speed=1.0, force=20.0),
    "gripper": RobotType("gripper", {"grip": 1.0, "push": 0.5}, speed=0.8, force=20.0),
    "scout": RobotType("scout", {"camera": 1.0}, speed=1.2, force=10.0, radius=0.2, mass=6.0),
}


def bench_mission(robots: int, objects: int, seed: int = 0) -> Mission:
    """An arena sized for the crowd (about 8 m^2 per body), 3/4 boxes and 1/4 items."""
    rng = random.Random(seed)
    h = math.sqrt((robots + objects) * 8.0 / 1.5)
    w = 1.5 * h
    zones = tuple(Zone(f"z{i}", Rect(x - 1.5, y - 1.5, x + 1.5, y + 1.5))
                  for i, (x, y) in enumerate(((3, 3), (w - 3, 3), (3, h - 3), (w - 3, h - 3))))
    obstacles = tuple(Rect(x, y, x + 2.0, y + 0.6) for x, y in
                      ((w * 0.3, h * 0.3), (w * 0.6, h * 0.3),
                       (w * 0.3, h * 0.7), (w * 0.6, h * 0.7)))

    def spot() -> tuple[float, float]:
        while True:
            p = (rng.uniform(1.0, w - 1.0), rng.uniform(1.0, h - 1.0))
            if not any(o.contains(p[0], p[1], -1.0) for o in obstacles):
                return p

    names = list(TYPES)
    fleet = tuple(Robot(f"r{i}", names[i % 3], (*spot(), 0.0)) for i in range(robots))
    n_boxes = objects * 3 // 4
    boxes = tuple(Box(f"b{i}", spot(), (0.6, 0.6), mass=rng.choice((4.0, 6.0)), friction=0.5)
                  for i in range(n_boxes))
    items = tuple(Item(f"i{i}", spot()) for i in range(objects - n_boxes))
    tasks = tuple(Task(f"push-{b.id}", "push", (Role(caps=("push",), count=2),), object=b.id,
                       target=zones[k % 4].id) for k, b in enumerate(boxes))
    tasks += tuple(Task(f"carry-{it.id}", "carry", (Role(caps=("grip",), count=1),),
                        object=it.id, target=zones[k % 4].id) for k, it in enumerate(items))
    return Mission(id="bench-world", arena=Arena(w, h, zones, (Charger("c0", (w / 2, 1.0)),),
                                                 obstacles),
                   robot_types=dict(TYPES), robots=fleet, tasks=tasks, boxes=boxes, items=items)


class Driver:
    """Keeps the fleet busy: a scripted stand-in for the agents (no messaging)."""

    def __init__(self, mission: Mission, seed: int):
        self.m = mission
        self.rng = random.Random(seed + 1)
        self.next_box = 0
        self.next_item = 0
        self.busy_until: dict[str, float] = {}

    def commands(self, sim) -> list[Command]:
        out: list[Command] = []
        t = sim.time
        robots = self.m.robots
        for k, r in enumerate(robots):
            if self.busy_until.get(r.id, -1.0) > t:
                continue
            self.busy_until[r.id] = t + 15.0
            if r.type == "pusher" and self.m.boxes:
                # Pushers work in pairs on the same box.
                b = self.m.boxes[(k // 6) % len(self.m.boxes)]
                task = self.m.task_by_id[f"push-{b.id}"]
                gx, gy = self.m.arena.zone(task.target).rect.center
                out.append(Command(robot=r.id, kind="push", task=task.id, target=b.id, x=gx, y=gy))
            else:
                x = self.rng.uniform(1.0, self.m.arena.width - 1.0)
                y = self.rng.uniform(1.0, self.m.arena.height - 1.0)
                out.append(Command(robot=r.id, kind="goto", x=x, y=y))
        return out


def run(robots: int = 100, objects: int = 200, seconds: float = 60.0, seed: int = 0) -> dict:
    """Step the generated arena for `seconds` sim seconds; returns the JSON summary."""
    from world.sim import CONTROL_EVERY, WorldSim
    from world.space import DT

    mission = bench_mission(robots, objects, seed)
    sim = WorldSim(mission, seed=seed)
    driver = Driver(mission, seed)
    steps = int(round(seconds / DT))
    times: list[float] = []
    clock = time.perf_counter
    wall0 = clock()
    for k in range(steps):
        if k % (CONTROL_EVERY * 15) == 0:
            for c in driver.commands(sim):
                sim.apply(c)
        t0 = clock()
        sim.step()
        times.append(clock() - t0)
    wall = clock() - wall0
    times.sort()
    return {
        "robots": robots, "objects": objects, "sim_seconds": steps * DT,
        "wall_seconds": round(wall, 3),
        "real_time_factor": round(steps * DT / wall, 2),
        "step_ms": {"median": round(statistics.median(times) * 1e3, 4),
                    "p99": round(times[int(0.99 * (len(times) - 1))] * 1e3, 4),
                    "max": round(times[-1] * 1e3, 4)},
        "achieved": sum(e.state == "achieved" for e in sim.drain_task_events()),
    }


def run_mission_bench(path: str, seed: int = 0, timeout: float = 1200.0) -> dict:
    """Run a library mission with the scripted crew (muster.crew); RTF and step times."""
    from missions.loader import load_mission
    from muster.crew import Crew
    from world.sim import CONTROL_EVERY, WorldSim
    from world.space import DT

    mission = load_mission(path)
    sim = WorldSim(mission, seed=seed)
    crew = Crew(sim)
    times: list[float] = []
    clock = time.perf_counter
    wall0 = clock()
    while sim.time < timeout and not crew.finished():
        crew.tick()
        for _ in range(CONTROL_EVERY):
            t0 = clock()
            sim.step()
            times.append(clock() - t0)
    wall = clock() - wall0
    times.sort()
    return {
        "mission": mission.id, "robots": len(mission.robots),
        "objects": len(mission.boxes) + len(mission.items), "achieved": crew.finished(),
        "sim_seconds": round(sim.time, 3), "wall_seconds": round(wall, 3),
        "real_time_factor": round(sim.time / wall, 2),
        "step_ms": {"median": round(statistics.median(times) * 1e3, 4),
                    "p99": round(times[int(0.99 * (len(times) - 1))] * 1e3, 4),
                    "max": round(times[-1] * 1e3, 4)},
    }


def register(bench_app: typer.Typer) -> None:
    @bench_app.command("world")
    def world_cmd(
        robots: int = typer.Option(100, "--robots", min=1, help="robots in the arena"),
        objects: int = typer.Option(200, "--objects", min=0, help="boxes and items"),
        seconds: float = typer.Option(60.0, "--seconds", min=0.1, help="sim seconds to step"),
        seed: int = typer.Option(0, "--seed"),
        json_file: Path = typer.Option(None, "--json", help="write the summary here"),
        mission: Path = typer.Option(None, "--mission",
                                     help="run this mission with a scripted crew instead"),
    ) -> None:
        """Real-time factor of the world physics (no messaging).

        Steps a generated arena (--robots, --objects) for --seconds of sim time, or, with
        --mission, a mission file driven by a scripted crew until every task is achieved.
        Example: muster bench world --robots 100 --objects 200 --seconds 60 --json world.json
        """
        from .errors import user_errors

        with user_errors():
            res = run_mission_bench(str(mission), seed) if mission else run(robots, objects,
                                                                             seconds, seed)
        label = f"{res['mission']} (achieved: {res['achieved']}), " if mission else ""
        typer.echo(f"world: {label}{res['robots']} robots, {res['objects']} objects, "
                   f"{res['sim_seconds']:.1f} sim s in {res['wall_seconds']:.2f} wall s")
        typer.echo(f"  real-time factor {res['real_time_factor']:.1f}x   step median "
                   f"{res['step_ms']['median']:.3f} ms   p99 {res['step_ms']['p99']:.3f} ms")
        if json_file is not None:
            json_file.parent.mkdir(parents=True, exist_ok=True)
            json_file.write_text(json.dumps(res, indent=2) + "\n")

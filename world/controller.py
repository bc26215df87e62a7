"""Low-level controllers: what a body does with the last command it was given.

`Controller.command()` turns a `Command` into a mode (or an immediate action such as grip or
board); `Controller.tick()` runs at the control rate (below the physics rate) and sets every
robot's motor target velocity: follow the planned path, push a box with the other pushers
(`world.pushing`), hold still, or step aside for something on the move. Robot-robot separation
and steering around boxes come from `world.avoidance`, static obstacles from `world.planner`.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

import numpy as np
import pymunk

from missions.model import Mission, Point
from protocol.messages import RELEASING_KINDS, Command

from . import avoidance, claims
from .bodies import DOCK, DWELL, GOTO, IDLE, INSPECT, PUSH, RobotBody
from .handling import Handling
from .pushing import Pushing
from .space import SOLID, Bodies

WAYPOINT_TOL = 0.25  # m: intermediate waypoints are passed, not hit
GOAL_TOL = 0.08  # m: final arrival tolerance of goto / inspect
DWELL_TOL = 0.3
DOCK_RADIUS = 0.4  # m: a robot this close to a charger's point can dock
ARRIVE_GAIN = 2.0  # 1/s: slow down over the last metre (no overshoot at the control rate)
STUCK_TIME = 2.0  # s without 0.1 m of progress means stuck
STUCK_NEAR = 1.0  # m: stuck this close to an occupied goal counts as arrived (crowded spot)
CROWD_FILTER = pymunk.ShapeFilter(mask=SOLID)


class Controller:
    def __init__(self, mission: Mission, bodies: Bodies, rng: random.Random):
        self.mission = mission
        self.b = bodies
        self.rng = rng
        self.handling = Handling(mission, bodies)
        self.robots = list(bodies.robots.values())
        self.boxes = list(bodies.boxes.values())
        self.box_index = {bx.id: i for i, bx in enumerate(self.boxes)}
        self.robot_index = {rb.id: i for i, rb in enumerate(self.robots)}
        self.pushing = Pushing(bodies.boxes, bodies.planners, self._follow)
        # Whether a task is achieved (set by the sim): a robot holding a place for a finished
        # task is idle and makes way like any other.
        self.task_done: Callable[[str], bool] = lambda task: False
        n, m = len(self.robots), len(self.boxes)
        self.disc_radius = np.concatenate((
            np.array([r.radius for r in self.robots]),
            np.array([math.hypot(*bx.half) for bx in self.boxes])))
        self.robot_radius = self.disc_radius[:n]
        self._near2 = avoidance.reach2(self.robot_radius, self.disc_radius)

    # ---------------------------------------------------------------- commands

    def command(self, rb: RobotBody, cmd: Command, t: float) -> str | None:
        """Adopt `cmd`; returns None, or why it was refused (the body then just holds)."""
        if rb.carrier and cmd.kind not in ("alight", "stop"):
            return "boarded: only alight or stop"  # a rider keeps its task and its seat
        held = claims.refusal(rb, cmd, self.robots)
        if held is not None:
            return held  # the body goes on with what it did (the refused robot's agent yields)
        # A stopped robot works on nothing (it was counted in `task_event.robots` of the task
        # its stop named, and a second coalition's robot, held back by no one, joined it).
        rb.command, rb.task = cmd, ("" if cmd.kind == "stop" else cmd.task)
        rb.coalition = "" if cmd.kind in RELEASING_KINDS else cmd.coalition
        rb.pushing = False
        if cmd.kind != "dock" and rb.docked:
            rb.docked = ""
        kind = cmd.kind
        if kind in ("goto", "inspect", "dwell"):
            mode = {"goto": GOTO, "inspect": INSPECT, "dwell": DWELL}[kind]
            if kind == "dwell" and self.mission.zero_travel:
                # All work at one place: presence is immediate, the body does not move.
                self._hold(rb, arrived=True)
                rb.mode = DWELL
                return None
            self._go(rb, mode, (cmd.x, cmd.y), DWELL_TOL if mode == DWELL else GOAL_TOL, t)
            return None
        if kind == "dock":
            charger = self.b.chargers.get(cmd.target)
            if charger is None:
                self._hold(rb)
                return f"unknown charger {cmd.target!r}"
            rb.charger = charger.id
            self._go(rb, DOCK, charger.pos, GOAL_TOL, t)
            return None
        if kind == "push":
            if cmd.target not in self.b.boxes:
                self._hold(rb)
                return f"unknown box {cmd.target!r}"
            rb.mode, rb.box, rb.goal, rb.push_phase = PUSH, cmd.target, (cmd.x, cmd.y), 0
            rb.path, rb.path_goal, rb.arrived = [], None, False
            rb.watch_best, rb.watch_t = math.inf, t
            return None
        self._hold(rb)
        if kind == "undock":
            rb.docked = ""
            return None
        if kind == "stop":
            return None
        return self.handling.act(rb, cmd)

    def _hold(self, rb: RobotBody, arrived: bool = False) -> None:
        rb.mode, rb.path, rb.path_goal, rb.arrived, rb.box = IDLE, [], None, arrived, ""

    def _go(self, rb: RobotBody, mode: int, goal: Point, tol: float, t: float) -> None:
        rb.mode, rb.goal, rb.tol, rb.arrived, rb.box = mode, goal, tol, False, ""
        rb.path = self.b.planners[rb.radius].path(rb.last_pos, goal)
        rb.path_goal = goal
        rb.watch_best, rb.watch_t = math.inf, t

    # ---------------------------------------------------------------- control tick

    def tick(self, t: float, rpos: np.ndarray, bdata: np.ndarray) -> np.ndarray:
        """One control update; returns the motor target velocity (n, 2) of every robot.

        rpos: (n, 4) x, y, vx, vy per robot; bdata: (m, 5) x, y, vx, vy, angle per box.
        """
        robots = self.robots
        pos = rpos[:, :2].tolist()
        boxes = bdata.tolist()
        vel = [(0.0, 0.0)] * len(robots)
        moving: list[int] = []
        pushers = self._pushers()
        self.pushing.begin_tick()
        for i, rb in enumerate(robots):
            p = (pos[i][0], pos[i][1])
            rb.last_pos = p
            if rb.carrier:
                continue
            if rb.mode == DOCK:
                if not rb.arrived and self._near_charger(rb, p):
                    rb.arrived, rb.path = True, []
                if rb.arrived:
                    rb.docked = rb.charger
            if rb.stopped or rb.mode == IDLE or rb.arrived:
                continue
            if rb.mode == PUSH:
                v = self.pushing.velocity(rb, p, boxes, pushers[rb.box], t)
            else:
                v = self._follow(rb, p, t)
            vel[i] = v
            if v != (0.0, 0.0):
                moving.append(i)
        if moving:
            moving += self._make_way(rpos, boxes, vel, moving, pushers)
            self._avoid(moving, rpos, bdata, vel, pushers)
        self._headings(rpos)
        return np.array(vel, dtype=np.float64).reshape(-1, 2)

    def _near_charger(self, rb: RobotBody, p: Point) -> bool:
        c = self.b.chargers[rb.charger].pos
        return math.hypot(p[0] - c[0], p[1] - c[1]) <= DOCK_RADIUS

    def _pushers(self) -> dict[str, list[RobotBody]]:
        """Robots in PUSH mode by box, in mission order (the first one's goal steers the box)."""
        out: dict[str, list[RobotBody]] = {bx.id: [] for bx in self.boxes}
        for rb in self.robots:
            if rb.mode == PUSH and not rb.carrier and not rb.stopped:
                out[rb.box].append(rb)
        return out

    def _follow(self, rb: RobotBody, p: Point, t: float) -> tuple[float, float]:
        while rb.path:
            tx, ty = rb.path[0]
            dx, dy = tx - p[0], ty - p[1]
            d = math.hypot(dx, dy)
            last = len(rb.path) == 1
            if d > (rb.tol if last else WAYPOINT_TOL):
                break
            rb.path.pop(0)
        else:
            rb.arrived = True
            return (0.0, 0.0)
        if self._stuck(rb, p, t):
            return (0.0, 0.0)
        vmax = rb.speed
        s = min(vmax, ARRIVE_GAIN * d) if len(rb.path) == 1 else vmax
        return (dx / d * s, dy / d * s)

    def _stuck(self, rb: RobotBody, p: Point, t: float) -> bool:
        """Stuck detector: no 0.1 m closer to the goal in STUCK_TIME. Stuck near a goal that
        something else occupies counts as arrived (a crowded spot); otherwise a sideways
        detour is tried."""
        goal = rb.path[-1]
        left = math.hypot(goal[0] - p[0], goal[1] - p[1])
        if left < rb.watch_best - 0.1:
            rb.watch_best, rb.watch_t = left, t
            return False
        if t - rb.watch_t < STUCK_TIME:
            return False
        rb.watch_best, rb.watch_t = left, t
        if left < STUCK_NEAR and rb.mode != PUSH and self._crowded(goal, rb):
            rb.path, rb.arrived = [], True
            return True
        tx, ty = rb.path[0]
        d = math.hypot(tx - p[0], ty - p[1]) or 1.0
        off = 0.8 * self.rng.choice((-1.0, 1.0))
        rb.path.insert(0, (p[0] - (ty - p[1]) / d * off, p[1] + (tx - p[0]) / d * off))
        rb.watch_best = math.inf  # progress is now measured to the detour point
        return False

    def _crowded(self, goal: Point, rb: RobotBody) -> bool:
        """Is some other solid body (robot, box, obstacle) where `rb` wants to be?"""
        query = self.b.space.point_query(goal, rb.radius + 0.3, CROWD_FILTER)
        return any(q.shape is not None and q.shape.body is not rb.body for q in query)

    def _avoid(self, moving: list[int], rpos: np.ndarray, bdata: np.ndarray,
               vel: list[tuple[float, float]], pushers: dict[str, list[RobotBody]]) -> None:
        n = len(self.robots)
        si: list[int] = []
        sj: list[int] = []
        for i in moving:
            rb = self.robots[i]
            if rb.mode == PUSH:
                # Its own box is not an obstacle (Pushing routes around it), nor are the
                # robots pushing with it.
                si.append(i)
                sj.append(n + self.box_index[rb.box])
                for o in pushers[rb.box]:
                    si.append(i)
                    sj.append(self.robot_index[o.id])
            for pid in rb.passengers:
                si.append(i)
                sj.append(self.robot_index[pid])
        for rb in self.robots:
            if rb.carrier or rb.retired:  # on its carrier, or off the floor: in nobody's way
                si.extend(moving)
                sj.extend([self.robot_index[rb.id]] * len(moving))
        mask = np.zeros(n, dtype=bool)
        mask[moving] = True
        discs = np.concatenate((rpos[:, :2], bdata[:, :2])) if len(bdata) else rpos[:, :2]
        v = np.array(vel, dtype=np.float64).reshape(-1, 2)
        vmax = np.array([rb.speed for rb in self.robots])
        out = v + avoidance.steer(rpos[:, :2], self.robot_radius, v, vmax, mask, discs,
                                  self.disc_radius, self._near2, np.array(si, dtype=np.intp),
                                  np.array(sj, dtype=np.intp))
        sp = np.sqrt((out ** 2).sum(axis=1))
        out *= np.where(sp > vmax, vmax / np.maximum(sp, 1e-9), 1.0)[:, None]
        rows = out.tolist()
        for i in moving:
            vel[i] = (rows[i][0], rows[i][1])

    def _make_way(self, rpos: np.ndarray, boxes: list[list[float]],
                  vel: list[tuple[float, float]], moving: list[int],
                  pushers: dict[str, list[RobotBody]]) -> list[int]:
        """Idle robots step aside for robots on the move and boxes being pushed; returns them.

        Idle: holding still after `stop` or a `goto`, or still at a dwell/inspect place or
        behind a box whose task is achieved. Robots working on an open task hold their ground.
        """
        done = self.task_done
        busy = set(moving)
        idle = [i for i, rb in enumerate(self.robots)
                if i not in busy and not (rb.carrier or rb.stopped or rb.docked or rb.retired)
                and (rb.mode == IDLE or (rb.mode == GOTO and rb.arrived)
                     or (rb.mode in (DWELL, INSPECT, PUSH) and (rb.arrived or rb.mode == PUSH)
                         and (not rb.task or done(rb.task))))]
        if not idle:
            return []
        centres, radii, heads = [], [], []
        for i in moving:
            vx, vy = vel[i]
            sp = math.hypot(vx, vy)
            centres.append(rpos[i, :2])
            radii.append(self.robot_radius[i])
            heads.append((vx / sp, vy / sp))
        n = len(self.robots)
        for bid, group in pushers.items():
            active = [rb for rb in group if rb.pushing]
            if active and bid in self.pushing.faces:
                k = self.box_index[bid]
                vx = sum(vel[self.robot_index[rb.id]][0] for rb in active)
                vy = sum(vel[self.robot_index[rb.id]][1] for rb in active)
                sp = math.hypot(vx, vy)
                if sp > 1e-6:
                    centres.append(boxes[k][:2])
                    radii.append(self.disc_radius[n + k])
                    heads.append((vx / sp, vy / sp))
        idx = np.array(idle)
        vmax = np.array([self.robots[i].speed for i in idle])
        v = avoidance.make_way(rpos[idx, :2], self.robot_radius[idx], vmax, np.array(centres),
                               np.array(radii), np.array(heads))
        out = []
        for k, i in enumerate(idle):
            if v[k, 0] != 0.0 or v[k, 1] != 0.0:
                vel[i] = (float(v[k, 0]), float(v[k, 1]))
                out.append(i)
        return out

    def _headings(self, rpos: np.ndarray) -> None:
        """Heading follows the velocity of a robot that moves (its body does not rotate)."""
        vx, vy = rpos[:, 2], rpos[:, 3]
        moving = np.nonzero(vx * vx + vy * vy > 0.0025)[0]
        if len(moving):
            heads = np.arctan2(vy[moving], vx[moving]).tolist()
            for i, h in zip(moving.tolist(), heads):
                self.robots[i].heading = h

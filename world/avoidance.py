"""Local avoidance: robot-robot separation and steering around boxes, vectorised with numpy.

Static obstacles are the planner's job (`world.planner`); this handles what moves. Each moving
robot feels every disc (other robots, boxes as their circumscribed discs) whose gap is below
RANGE: a push away that grows as the gap closes, plus a tangential "vortex" term for obstacles
ahead, turned to the side the robot is already heading, so two robots meeting head-on both
swerve to their own right instead of stalling in a symmetric deadlock. The close pairs come from
one dense pass over squared centre distances (robots x discs, a few vector operations); the
rest is computed on those few pairs only.
"""

from __future__ import annotations

import numpy as np

RANGE = 0.45  # m of gap within which a disc is felt
K_AWAY = 0.8
K_TANGENT = 1.2


def reach2(radius: np.ndarray, disc_radius: np.ndarray) -> np.ndarray:
    """(n, k) squared centre distances below which robot i feels disc j (computed once)."""
    return (radius[:, None] + disc_radius[None, :] + RANGE) ** 2


def steer(pos: np.ndarray, radius: np.ndarray, vel: np.ndarray, vmax: np.ndarray,
          moving: np.ndarray, discs: np.ndarray, disc_radius: np.ndarray, near2: np.ndarray,
          skip_i: np.ndarray, skip_j: np.ndarray) -> np.ndarray:
    """Velocity corrections (n, 2) for robots at `pos` wanting `vel` (rows of non-moving
    robots stay 0).

    moving (n,) bool; discs (k, 2) and disc_radius (k,): what to avoid, the first n of them
    being the robots themselves (a robot never avoids itself); near2 = reach2(...);
    (skip_i, skip_j): further pairs not to avoid (its own box while pushing, its co-pushers,
    its carrier or passengers).
    """
    n, k = len(pos), len(discs)
    out = np.zeros_like(pos)
    if n == 0 or k == 0:
        return out
    dx = pos[:, 0:1] - discs[:, 0]
    dy = pos[:, 1:2] - discs[:, 1]
    d2 = dx * dx
    d2 += dy * dy
    diag = np.arange(n)
    d2[diag, diag] = np.inf
    if len(skip_i):
        d2[skip_i, skip_j] = np.inf
    close = d2 < near2
    close &= moving[:, None]
    i, j = np.nonzero(close)
    if len(i) == 0:
        return out
    dv = np.stack((dx[i, j], dy[i, j]), axis=1)
    dist = np.sqrt(d2[i, j])
    gap = dist - radius[i] - disc_radius[j]
    away = dv / np.maximum(dist, 1e-9)[:, None]
    w = np.clip((RANGE - gap) / RANGE, 0.0, 1.0)
    v = vel[i]
    vhat = v / np.maximum(np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2), 1e-9)[:, None]
    ahead = np.clip(-(away * vhat).sum(axis=1), 0.0, 1.0)  # 1 when the disc is straight ahead
    tang = np.stack((-away[:, 1], away[:, 0]), axis=1)
    # Round the side it already heads for; near head-on (|cos| < 0.3) always the same side, so
    # the choice cannot flip from one tick to the next.
    side = np.where((tang * vhat).sum(axis=1) < -0.3, -1.0, 1.0)[:, None]
    push = (K_AWAY * (w * w))[:, None] * away + (K_TANGENT * w * ahead)[:, None] * side * tang
    np.add.at(out, i, push * vmax[i][:, None])
    return out


YIELD_GAP = 0.1  # m: an idle robot this close to something on the move steps aside


def make_way(pos: np.ndarray, radius: np.ndarray, vmax: np.ndarray, discs: np.ndarray,
             disc_radius: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Velocities (a, 2) for idle robots at `pos` to step out of the way of active discs.

    discs (b, 2) with disc_radius (b,) and unit `heading` (b, 2): robots on the move (their
    commanded direction) and boxes being pushed (their push direction). An idle robot within
    YIELD_GAP of one steps sideways off its line of travel, so a push or a passing robot is not
    blocked by a robot that merely stands there holding its place with its motor.
    """
    out = np.zeros_like(pos)
    if len(pos) == 0 or len(discs) == 0:
        return out
    dx = pos[:, 0:1] - discs[:, 0]
    dy = pos[:, 1:2] - discs[:, 1]
    dist = np.sqrt(dx * dx + dy * dy)
    gap = dist - radius[:, None] - disc_radius[None, :]
    i, j = np.nonzero(gap < YIELD_GAP)
    if len(i) == 0:
        return out
    away = np.stack((dx[i, j], dy[i, j]), axis=1) / np.maximum(dist[i, j], 1e-9)[:, None]
    m = heading[j]
    ahead = (away * m).sum(axis=1)
    keep = ahead > -0.2  # only what is coming towards us (or alongside), not moving away
    i, away, m, ahead = i[keep], away[keep], m[keep], ahead[keep]
    aside = away - ahead[:, None] * m
    norm = np.sqrt((aside * aside).sum(axis=1))
    right = np.stack((m[:, 1], -m[:, 0]), axis=1)  # straight ahead: go to its right
    aside = np.where((norm > 0.2)[:, None], aside / np.maximum(norm, 1e-9)[:, None], right)
    np.add.at(out, i, aside + 0.3 * away)
    sp = np.sqrt((out * out).sum(axis=1))
    return out * (np.where(sp > 0, 0.6 * vmax / np.maximum(sp, 1e-9), 0.0))[:, None]

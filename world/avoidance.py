"""Local avoidance: robot-robot separation and steering around boxes, vectorised with numpy.

Static obstacles are the planner's job (`world.planner`); this handles what moves. Each moving
robot feels every disc (other robots, boxes as their circumscribed discs) whose gap is below
RANGE: a push away that grows as the gap closes, plus a tangential "vortex" term for obstacles
ahead, turned to the side the robot is already heading, so two robots meeting head-on both
swerve to their own right instead of stalling in a symmetric deadlock. The pairwise distance
matrix is dense (robots x discs), then the rest is computed only on the few close pairs.
"""

from __future__ import annotations

import numpy as np

RANGE = 0.45  # m of gap within which a disc is felt
K_AWAY = 0.8
K_TANGENT = 1.2


def steer(pos: np.ndarray, radius: np.ndarray, vel: np.ndarray, vmax: np.ndarray,
          discs: np.ndarray, disc_radius: np.ndarray, ignore: np.ndarray) -> np.ndarray:
    """Return velocity corrections (n, 2) for robots at `pos` wanting to move with `vel`.

    discs (k, 2), disc_radius (k,): what to avoid. ignore (n, k) bool: pairs not to avoid (the
    robot itself, its own box while pushing, its co-pushers, its carrier).
    """
    out = np.zeros_like(pos)
    if len(pos) == 0 or len(discs) == 0:
        return out
    d = pos[:, None, :] - discs[None, :, :]
    dist = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)
    gap = dist - radius[:, None] - disc_radius[None, :]
    close = (gap < RANGE) & ~ignore
    i, j = np.nonzero(close)
    if len(i) == 0:
        return out
    dv = d[i, j]
    dd = np.maximum(dist[i, j], 1e-9)[:, None]
    away = dv / dd
    w = np.clip((RANGE - gap[i, j]) / RANGE, 0.0, 1.0)
    v = vel[i]
    vn = np.maximum(np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2), 1e-9)[:, None]
    vhat = v / vn
    ahead = np.clip(-(away * vhat).sum(axis=1), 0.0, 1.0)  # 1 when the disc is straight ahead
    tang = np.stack((-away[:, 1], away[:, 0]), axis=1)
    side = np.where((tang * vhat).sum(axis=1) < 0.0, -1.0, 1.0)[:, None]
    push = (K_AWAY * (w * w))[:, None] * away + (K_TANGENT * w * ahead)[:, None] * side * tang
    np.add.at(out, i, push * vmax[i][:, None])
    return out

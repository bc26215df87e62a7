"""Getting out of the way: a free robot with nothing to do does not stand in a drop zone.

Robots that delivered an item or pushed a box into a zone stood there, idle, and the next
carriers met a crowd at the zone's edge (the warehouse run of seed 5 took 554 s against
about 130: a carrier jammed among idle robots at the drop zone). The world's controller makes
an idle robot step aside only when something on the move touches it; this parks it instead,
just outside the zone, before anyone needs to pass.
"""

from __future__ import annotations

import math

from missions.model import Mission, Point, Rect

# m: a robot this close to a zone (or inside) is in the way. At 0.5 m, with robots parked 1 m
# out, thirteen robots stood in a band 0.4-1.9 m off a zone's edge (30 robots, zone west), and
# a 3-robot push could not get its box through them into the zone for 470 s.
PARK_MARGIN = 1.5
PARK_CLEAR = 2.5  # m beyond the zone's edge where it parks: room for a box and its pushers


def _grown(r: Rect, d: float) -> Rect:
    return Rect(r.xmin - d, r.ymin - d, r.xmax + d, r.ymax + d)


def park_spot(mission: Mission, pos: Point, radius: float, zones: set[str]) -> Point | None:
    """Where a robot at `pos` should go to be out of the way of `zones` (ids of the zones
    tasks still deliver to), or None when it is in nobody's way."""
    a = mission.arena
    rects = {z.id: z.rect for z in a.zones if z.id in zones}
    for zid, r in rects.items():
        if not _grown(r, PARK_MARGIN + radius).contains(*pos):
            continue
        cx, cy = r.center
        dx, dy = pos[0] - cx, pos[1] - cy
        n = math.hypot(dx, dy)
        dx, dy = (dx / n, dy / n) if n > 1e-6 else (1.0, 0.0)
        out = _grown(r, PARK_CLEAR + radius)
        # Along (dx, dy) from the centre to the grown rectangle's edge.
        tx = ((out.xmax if dx > 0 else out.xmin) - cx) / dx if abs(dx) > 1e-9 else math.inf
        ty = ((out.ymax if dy > 0 else out.ymin) - cy) / dy if abs(dy) > 1e-9 else math.inf
        t = min(tx, ty)
        spot = (min(max(cx + dx * t, radius), a.width - radius),
                min(max(cy + dy * t, radius), a.height - radius))
        if any(_grown(o, PARK_MARGIN).contains(*spot) for o in rects.values()):
            # Against a wall the way out may be back into the zone: go round it sideways.
            spot = (min(max(cx - dy * t, radius), a.width - radius),
                    min(max(cy + dx * t, radius), a.height - radius))
            if any(_grown(o, PARK_MARGIN).contains(*spot) for o in rects.values()):
                return None
        return spot
    return None

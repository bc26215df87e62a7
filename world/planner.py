"""Global paths around the arena's static obstacles: a visibility graph over inflated rectangles.

Obstacles in a mission are few axis-aligned rectangles, so the shortest path for a disc of radius
r runs through corners of the rectangles grown by r (plus a clearance). The corner-to-corner
edges are computed once per robot radius; a query only adds the start and goal edges and runs
Dijkstra. Moving things (robots, boxes) are left to the local avoidance in `world.avoidance`.
"""

from __future__ import annotations

import heapq
import math

from missions.model import Point, Rect

from .geometry import inflate, segment_crosses, strictly_inside

CLEARANCE = 0.08  # m kept between a robot's edge and an obstacle on planned paths
CORNER_EPS = 0.02  # corners are pushed slightly out so the segments between them are free


class Planner:
    """Shortest obstacle-free polylines for discs of one radius in one arena."""

    def __init__(self, width: float, height: float, obstacles: tuple[Rect, ...], radius: float):
        m = radius + CLEARANCE
        self.width, self.height, self.radius = width, height, radius
        self.rects = [inflate(o, m) for o in obstacles]
        self.tight = [inflate(o, radius) for o in obstacles]
        self.bounds = (m, m, width - m, height - m)
        self.nodes: list[Point] = []
        for r in self.rects:
            e = CORNER_EPS
            for p in ((r.xmin - e, r.ymin - e), (r.xmax + e, r.ymin - e),
                      (r.xmax + e, r.ymax + e), (r.xmin - e, r.ymax + e)):
                if self._in_bounds(p) and not any(strictly_inside(o, *p) for o in self.rects):
                    self.nodes.append(p)
        n = len(self.nodes)
        self.edges: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        for i in range(n):
            for j in range(i + 1, n):
                if self.clear(self.nodes[i], self.nodes[j]):
                    d = math.dist(self.nodes[i], self.nodes[j])
                    self.edges[i].append((j, d))
                    self.edges[j].append((i, d))

    def _in_bounds(self, p: Point) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 <= p[0] <= x1 and y0 <= p[1] <= y1

    def fits(self, p: Point) -> bool:
        """A disc of this planner's radius fits at `p`: inside the walls, off every obstacle
        (touching allowed, no clearance)."""
        r = self.radius + 0.01
        return (r <= p[0] <= self.width - r and r <= p[1] <= self.height - r
                and not any(strictly_inside(o, *p) for o in self.tight))

    def clear(self, a: Point, b: Point) -> bool:
        """No inflated obstacle's interior lies on a-b (those containing an endpoint are ignored,
        so a robot that starts or ends hugging an obstacle can still leave or reach it)."""
        for r in self.rects:
            if strictly_inside(r, *a) or strictly_inside(r, *b):
                continue
            if segment_crosses(r, a, b):
                return False
        return True

    def path(self, start: Point, goal: Point) -> list[Point]:
        """Waypoints from `start` (excluded) to `goal` (included); [goal] when no path exists."""
        if not self.rects or self.clear(start, goal):
            return [goal]
        n = len(self.nodes)
        s, g = n, n + 1
        pts = self.nodes + [start, goal]
        dist = {s: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, s)]
        done: set[int] = set()
        while heap:
            d, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            if u == g:
                break
            for v, w in self._neighbours(u, pts, n, goal):
                nd = d + w
                if nd < dist.get(v, math.inf):
                    dist[v], prev[v] = nd, u
                    heapq.heappush(heap, (nd, v))
        if g not in prev:
            return [goal]
        out = [goal]
        u = prev[g]
        while u != s:
            out.append(pts[u])
            u = prev[u]
        out.reverse()
        return out

    def _neighbours(self, u: int, pts: list[Point], n: int, goal: Point):
        if u < n:
            yield from self.edges[u]
            if self.clear(pts[u], goal):
                yield n + 1, math.dist(pts[u], goal)
        elif u == n:  # start: to every visible corner (start-goal was checked by the caller)
            for j in range(n):
                if self.clear(pts[u], pts[j]):
                    yield j, math.dist(pts[u], pts[j])

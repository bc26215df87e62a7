"""Sim time in a real run: the world is the clock (docs/architecture.md §1, §6).

The world stamps its telemetry with its sim time and its speed (sim seconds per wall second).
Between two samples a receiver extrapolates:

    now = last.time + (wall elapsed since it arrived) x last.speed

never going back (a decision core needs a monotonic `now`), ignoring a sample older than the
last one, and never further than a cap past the last sample, so that a stalled or dead world
stops the clock instead of letting it run away. The cap is the receiver's, in the pace of the
samples it reads (both about 20 missed samples):

- the agent reads its own `world/body`, sent every 0.05 sim s: 1.0 sim s (agent.clock);
- the monitor reads `world/state`, sent at most every 0.1 wall s whatever the speed (at x5,
  every 0.5 sim s): 2.0 wall s (monitor.state). A sim-seconds cap of 1.0 would stop its clock
  after two missed samples at x5.

Pure: wall times are passed in; the owner reads the real clock.
"""

from __future__ import annotations

import math


class WorldClock:
    """Estimate of the world's sim time from its telemetry samples.

    Args:
        max_sim_ahead: sim seconds the estimate may run past the last sample.
        max_wall_ahead: wall seconds it may run on from the last sample's arrival.
    """

    def __init__(self, *, max_sim_ahead: float = math.inf,
                 max_wall_ahead: float = math.inf) -> None:
        self.max_sim_ahead, self.max_wall_ahead = max_sim_ahead, max_wall_ahead
        self._time = -1.0  # sim time of the last sample (-1: none yet)
        self._wall = 0.0  # wall time that sample arrived
        self._speed = 1.0
        self._last = 0.0  # last value now() returned: the estimate never goes back

    @property
    def known(self) -> bool:
        """True once one world sample arrived."""
        return self._time >= 0.0

    @property
    def speed(self) -> float:
        """The last sample's sim seconds per wall second."""
        return self._speed

    def observe(self, sim_time: float, speed: float, wall: float) -> None:
        """A sample with sim time `sim_time` and `speed` arrived at wall time `wall`."""
        if sim_time < self._time:
            return  # an older sample overtaken by a newer one: keep the newer
        self._time, self._wall, self._speed = sim_time, wall, max(speed, 0.0)

    def now(self, wall: float) -> float:
        """The current sim time at wall time `wall` (monotonic; 0 before any sample)."""
        if not self.known:
            return self._last
        run = min(max(wall - self._wall, 0.0), self.max_wall_ahead)
        ahead = min(run * self._speed, self.max_sim_ahead)
        self._last = max(self._last, self._time + ahead)
        return self._last

    def wall_until(self, sim_time: float, wall: float) -> float:
        """Wall seconds from `wall` until the clock reads `sim_time` (0 if already there,
        inf if the clock does not run)."""
        left = sim_time - self.now(wall)
        if left <= 0.0:
            return 0.0
        if not self.known or self._speed <= 0.0:
            return math.inf
        return left / self._speed

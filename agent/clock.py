"""Sim time in a real run, as an agent reads it: the shared estimate (protocol.worldclock)
from its own `world/body` samples, which the world sends 20 times per sim second.
"""

from __future__ import annotations

from protocol.worldclock import WorldClock as SharedClock

MAX_EXTRAPOLATION = 1.0  # sim seconds past the last world/body sample (20 missed ones)


class WorldClock(SharedClock):
    """The agent's world clock: at most MAX_EXTRAPOLATION sim seconds past the last sample."""

    def __init__(self) -> None:
        super().__init__(max_sim_ahead=MAX_EXTRAPOLATION)

"""Message rates for the live view: messages per wall second by type over a sliding window.

Counted in BUCKET-wide slots of wall time, so that a rate reads a few dozen counters whatever
the traffic, and the memory it takes is bounded by the window, not by the messages.
"""

from __future__ import annotations

from collections import Counter, deque

BUCKET = 0.25  # wall s per bucket


class MessageRates:
    """Counts by type and wall time; `per_second` over the last `window` wall seconds."""

    def __init__(self, window: float) -> None:
        self.window = window
        self._buckets: deque[tuple[int, Counter[str]]] = deque()

    def count(self, type_name: str, wall: float) -> None:
        """One message of `type_name` seen at `wall`."""
        slot = int(wall / BUCKET)
        if not self._buckets or self._buckets[-1][0] < slot:
            self._buckets.append((slot, Counter()))
        self._buckets[-1][1][type_name] += 1

    def forget(self, wall: float) -> None:
        """Time reached `wall`: the buckets wholly before the window go."""
        lo = int((wall - self.window) / BUCKET)
        while self._buckets and self._buckets[0][0] <= lo:
            self._buckets.popleft()

    def per_second(self, wall: float, since: float) -> dict[str, float]:
        """Messages per wall second by type at `wall`, counting since `since` at most (the
        first input: a fresh monitor does not average over time it was not there)."""
        span = max(1.0, min(self.window, wall - since))
        lo = int((wall - self.window) / BUCKET)
        total: Counter[str] = Counter()
        for slot, counts in self._buckets:
            if slot > lo:
                total.update(counts)
        return {k: v / span for k, v in sorted(total.items())}

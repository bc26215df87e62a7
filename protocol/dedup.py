"""Duplicate detection from per-sender sequence numbers (docs/protocol.md: duplicates and
reordering are visible from `seq`). A receiver that must count things once (the monitor's
event log) keeps one of these; the decision cores are idempotent and need none."""

from __future__ import annotations

from .messages import Envelope

WINDOW = 4096  # a sequence number this far behind a sender's newest is taken as seen


class SeenFilter:
    def __init__(self, window: int = WINDOW):
        self.window = window
        self._newest: dict[str, int] = {}
        self._seen: dict[str, set[int]] = {}

    def fresh(self, env: Envelope) -> bool:
        """True the first time an envelope (sender, seq) is offered, False for its copies."""
        newest = self._newest.get(env.sender, -1)
        seen = self._seen.setdefault(env.sender, set())
        if env.seq <= newest - self.window or env.seq in seen:
            return False
        seen.add(env.seq)
        if env.seq > newest:
            self._newest[env.sender] = env.seq
            if len(seen) > 2 * self.window:
                floor = env.seq - self.window
                self._seen[env.sender] = {s for s in seen if s > floor}
        return True

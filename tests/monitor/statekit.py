"""Builders for reducer tests: envelopes with per-sender sequence numbers, and the smoke mission."""

from __future__ import annotations

from pathlib import Path

from missions.loader import load_mission
from protocol.codec import make_envelope
from protocol.messages import Award, Body, Envelope, Join, Leave, Member, TaskEvent

ROOT = Path(__file__).resolve().parents[2]


def smoke():
    return load_mission(ROOT / "missions/smoke.toml")


class Wire:
    """Makes envelopes as senders would (sequence numbers per sender)."""

    def __init__(self) -> None:
        self.seq: dict[str, int] = {}

    def env(self, sender: str, body: Body, sim_time: float = 0.0) -> Envelope:
        self.seq[sender] = self.seq.get(sender, 0) + 1
        return make_envelope(sender, self.seq[sender], body, sim_time, 1000.0 + sim_time)


def award(task: str, aid: str, *robots: str, coalition: str = "") -> Award:
    """An award; with `coalition`, a leader's recruit award completing that coalition."""
    return Award(task=task, auction_id=aid, coalition=coalition,
                 members=tuple(Member(robot=r, role=i, cost=1.0) for i, r in enumerate(robots)))


def join(task: str, aid: str, role: int = 0, ready: bool = False) -> Join:
    return Join(task=task, auction_id=aid, role=role, ready=ready)


def leave(task: str, aid: str, reason: str) -> Leave:
    return Leave(task=task, auction_id=aid, reason=reason)


def task_event(task: str, state: str, *robots: str, progress: float = 0.5) -> TaskEvent:
    return TaskEvent(task=task, state=state, progress=progress, robots=robots)

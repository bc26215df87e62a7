"""The strategy interface: what a pluggable allocation strategy decides, and what it can see.

The core owns the protocol mechanics (auctions, bids, coalitions, execution); a strategy only
answers three questions: which task should I pursue now (and do I lead its auction), what do I
bid when someone calls for bids, and when should I be woken up to reconsider. Two hooks serve
strategies that need more: it may give up a task it holds (`acquiesce`, ALLIANCE's
acquiescence), and send and receive messages of its own (`View.send`, `on_message`: the
protocol's `ext` message, docs/protocol.md §9.18). Strategies are registered by name with
their options (agent.strategies).
"""

from __future__ import annotations

import abc
import random
from dataclasses import dataclass, field
from typing import Any

from missions.model import Mission, Point
from missions.roles import suitable_robots
from missions.timing import STALL_AFTER
from protocol import extension
from protocol.messages import Extension

from .beliefs import Beliefs, OpenAuction
from .classify import Classifier
from .execution import Body


@dataclass(frozen=True)
class Selection:
    task: str
    lead: bool  # True: open the auction (or begin at once); False: wait for the designated lead


@dataclass(frozen=True)
class BidDecision:
    role: int = -1  # role to bid for, -1 = no bid
    cost: float = 0.0
    reason: str = ""  # no-bid reason (protocol.messages.NO_BID_REASONS)

    @property
    def bids(self) -> bool:
        return self.role >= 0


@dataclass(frozen=True)
class CoreConfig:
    auction_timeout: float = 1.0  # s: a round closes at this deadline if not everyone answered
    award_timeout: float = 2.0  # s: a bidder forgets its bid if no award came by then
    quiet_after: float = 0.5  # s in a coalition after which a robot stops answering no-bids
    lead_grace: float = 0.5  # s: a non-lead waits this long for the lead's auction
    # s: a ready member says ready again when a co-member joins (it may have subscribed to
    # the task's joins after our ready went out) and, until the world sees the task started,
    # after join_repeat s, then twice as long each time up to join_repeat_max (a lost join)
    join_repeat: float = 2.0
    join_repeat_max: float = 30.0
    retry_backoff: float = 0.1  # s: after a round that could not fill its roles ...
    retry_period: float = 2.0  # s: ... retried sooner only if beliefs changed meanwhile
    recruit_timeout: float = 10.0  # s: a short coalition disbands after this long
    # s: status heartbeat (0 disables the periodic part). Deaths travel by liveliness, so the
    # heartbeat only refreshes battery and pose for peers and the monitor.
    status_period: float = 20.0
    status_on_change: bool = True  # also publish a status whenever state or task changes ...
    status_min_gap: float = 1.0  # s: ... but at most once per gap (changes meanwhile coalesce)
    # s without progress (plus twice the task's duration) after which a member gives its
    # task up (agent.watchdog), and how far it then backs away from the task's object
    stall_after: float = STALL_AFTER
    back_off: float = 1.5


@dataclass
class View:
    """What a strategy may read (it must not mutate any of it), and its own random source:
    seeded from the run's seed and the robot's id, so that `muster sim` stays deterministic for
    a seed and no two robots draw the same numbers."""

    mission: Mission
    me: str
    beliefs: Beliefs
    classifier: Classifier
    body: Body
    config: CoreConfig
    rng: random.Random = field(default_factory=random.Random)
    strategy: str = ""  # the registered name of the strategy reading this view
    # messages the strategy sent (`send`); the core publishes them after the event it handles
    outbox: list[Extension] = field(default_factory=list)

    def send(self, kind: str, data: Any, task: str = "") -> None:
        """Send a message of this strategy's own to every robot running it: `data` is any
        msgpack-able value (None, bool, int, float, str, bytes, lists, tuples, maps), handed
        to their `Strategy.on_message` as tuples and maps."""
        self.outbox.append(Extension(strategy=self.strategy, kind=kind, task=task,
                                     body=extension.pack(data)))

    def my_free_at(self, now: float) -> tuple[float, Point]:
        """When and where this robot is free: now and here, or its commitments' end."""
        from .lookahead import fixed_task_of

        f = fixed_task_of(self.beliefs, self.me, now)
        if f is not None:
            return f.end, self.mission.task_end(self.beliefs.tasks[f.task].task)
        return now, self.body.pos


class Strategy(abc.ABC):
    name: str = "?"
    # A busy robot may take an award as its next task, queued behind its current one (a
    # strategy that plans ahead bids for its next task while the current one executes)
    plans_ahead: bool = False
    # It sends messages of its own (`View.send`): its robots listen to ext/<name>/*
    has_messages: bool = False
    # Its `wakeups` are honoured while the robot is in a coalition too, not only when it is
    # free to select (ALLIANCE's acquiescence falls due during a task that shows nothing)
    wakes_when_busy: bool = False

    def __init__(self, view: View, options: object = None):
        self.view = view
        self.options = options

    @abc.abstractmethod
    def select(self, now: float) -> Selection | None:
        """The task to pursue now, when the robot is free; None to stay idle."""

    @abc.abstractmethod
    def bid(self, auction: OpenAuction, now: float) -> BidDecision:
        """Answer a call for bids."""

    def wakeups(self, now: float) -> list[float]:
        """Future times at which the strategy wants to decide again (asked when the robot is
        free to select, and also while it is in a coalition when `wakes_when_busy`)."""
        return []

    def acquiesce(self, now: float) -> list[tuple[str, str]]:
        """The tasks this robot holds that the strategy gives up now, each with why in words:
        the core leaves their coalitions (leave reason "acquiesced") and backs away, as it
        does for a stall, but takes no failure penalty (the strategy keeps its own account).
        Asked at every decision while the robot is in a coalition."""
        return []

    def standby(self, now: float) -> Point | None:
        """Where a free robot with nothing selected should wait (None: anywhere out of the
        way, agent.parking). A strategy that knows the robot's next task sends it there
        ahead (planned: the schedule's travel assumes it leaves as soon as it is free)."""
        return None

    def undone(self) -> list[tuple[str, str]]:
        """Tasks this strategy will never pursue again, each with why (planned: its plan
        broke and it does not re-plan): a run with any cannot be achieved, and says why."""
        return []

    def on_message(self, sender: str, kind: str, task: str, data: Any, now: float) -> None:
        """A message of this strategy's own from robot `sender` (what its `View.send` sent);
        the robot decides again after it."""

    def expected_bidders(self, task: str, roles: tuple, now: float) -> set[str]:
        """Whose answer an auctioneer waits for: the suitable robots alive that are not in a
        coalition already (those answer only when they want the task, and a round does not
        wait for them)."""
        b = self.view.beliefs
        busy = b.busy_robots()
        return {r for r in suitable_robots(self.view.mission, roles, b.alive)
                if r not in busy and r != self.view.me}

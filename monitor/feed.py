"""The live view's event feed: which event records are notable, and how they read.

Flags tell the view how to highlight an item: "death" (a robot killed or lost), "realloc" (a
freed task got a new coalition), "achieved", "warn" (interruptions, rejections, faults,
blocked tasks); None for the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

from .events import Event

FLAGS = ("death", "realloc", "achieved", "warn")


@dataclass(frozen=True)
class FeedItem:
    t: float  # sim seconds
    kind: str
    text: str
    flag: str | None = None


def _robots(rec: Event) -> str:
    return ", ".join(rec.get("robots") or rec.get("members") or []) or "-"


_TEXT = {
    "robot_alive": (lambda r: f"{r['robot']} alive", None),
    "robot_dead": (lambda r: f"{r['robot']} lost (liveliness)", "death"),
    "robot_killed": (lambda r: f"{r['robot']} killed", "death"),
    "auction": (lambda r: f"{r['auctioneer']} auctions {r['task']}", None),
    "award": (lambda r: f"{r['auctioneer']} awards {r['task']} to {_robots(r)}", None),
    "task_started": (lambda r: f"{r['task']} started by {_robots(r)}", None),
    "task_interrupted": (lambda r: f"{r['task']} interrupted: {r.get('reason', '')}", "warn"),
    "task_achieved": (lambda r: f"{r['task']} achieved" + (f" by {_robots(r)}"
                                                           if r.get("robots") else ""),
                      "achieved"),
    "reassigned": (lambda r: f"{r['task']} reassigned to {_robots(r)} "
                             f"({r['t'] - r['freed_at']:.1f} s after it was freed)", "realloc"),
    "leave": (lambda r: f"{r['robot']} leaves {r['task']} ({r.get('reason', '')})", None),
    "rejected": (lambda r: f"{r.get('count', 1)} message(s) rejected: {r['reason']}", "warn"),
    "monitor_restart": (lambda r: f"monitor restarted ({r.get('recovered', 0)} recovered)",
                        "warn"),
    "run_end": (lambda r: "mission achieved" if r.get("achieved") else
                f"run ended: {r.get('reason', '')}", "warn"),
}


def feed_item(rec: Event) -> FeedItem | None:
    """The feed line for an event record, or None when it is not notable (joins, poses...)."""
    entry = _TEXT.get(rec["kind"])
    if entry is None:
        return None
    text, flag = entry
    if rec["kind"] == "run_end":
        flag = "achieved" if rec.get("achieved") else "warn"
    line = text(rec) + (" (recovered)" if rec.get("recovered") else "")
    return FeedItem(rec["t"], rec["kind"], line, flag)

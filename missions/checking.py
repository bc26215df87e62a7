"""What the meaning checks share: how entities are named in messages, and the problem sink."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from .errors import Problem
from .model import Mission


@dataclass
class Context:
    """How to name entities in messages, and which parts already failed structurally.

    The loader fills it so that a message says `tasks[3] (id 'push-1').reqno` exactly as the file
    is written; parts that already had a structural problem are skipped, so one mistake is not
    reported twice under different names.
    """

    file: str = ""
    labels: dict[str, list[str]] = field(default_factory=dict)  # section -> label per index
    broken: set[tuple[str, int]] = field(default_factory=set)  # (section, index) to skip
    short_form: set[int] = field(default_factory=set)  # task indices written with reqcap/reqno
    broken_types: set[str] = field(default_factory=set)  # robot types with structural problems
    fleet_ok: bool = True  # robot types and robots parsed: capability checks are meaningful
    arena_ok: bool = True  # arena parsed: geometry checks are meaningful

    def label(self, section: str, index: int, ident: str) -> str:
        known = self.labels.get(section)
        if known is not None and index < len(known):
            return known[index]
        return f"{section}[{index}] (id '{ident}')"


class Checker:
    """One validation pass over a mission: collects problems in order."""

    def __init__(self, mission: Mission, ctx: Context):
        self.m = mission
        self.ctx = ctx
        self.file = ctx.file or mission.source or "<mission>"
        self.out: list[Problem] = []

    def add(self, where: str, message: str) -> None:
        self.out.append(Problem(self.file, where, message))

    @property
    def arena_text(self) -> str:
        return f"[0, 0]..[{self.m.arena.width:g}, {self.m.arena.height:g}]"

    def inside(self, where: str, p: tuple[float, ...]) -> None:
        """Report a position outside the arena or inside an obstacle."""
        if not self.ctx.arena_ok:
            return
        if not self.m.arena.inside(p[0], p[1]):
            self.add(where, f"position [{p[0]:g}, {p[1]:g}] is outside the arena {self.arena_text}")
            return
        for k, o in enumerate(self.m.arena.obstacles):
            if o.contains(p[0], p[1]):
                self.add(where, f"position [{p[0]:g}, {p[1]:g}] is inside arena.obstacles[{k}] "
                                f"[{o.xmin:g}, {o.ymin:g}, {o.xmax:g}, {o.ymax:g}]")
                return


def names(items: Iterable[str]) -> str:
    items = list(items)
    return ", ".join(items) if items else "none"

"""The arena as text: zones, obstacles, chargers, boxes, items and robots on a character grid
(the live view's map panel). A character cell is about twice as tall as wide, so a cell
stands for s metres across and 2s metres up; the arena keeps its shape at any panel size.

Robots are drawn by a letter of their type (upper case while they work on a task), coloured by
state; a dead robot is a red ✖ where it was last seen. Later layers cover earlier ones: zones,
obstacles, chargers, items, boxes, robots, the selected robot last.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from rich.text import Text

from missions.model import Mission

if TYPE_CHECKING:
    from .state import MissionState

ROBOT_STYLE = {"executing": "bold cyan", "travelling": "yellow", "forming": "yellow",
               "auctioning": "magenta", "bidding": "magenta", "charging": "green",
               "boarded": "blue", "stopped": "bold red", "idle": "white"}
ZONE_STYLES = ("on grey23", "on dark_green", "on navy_blue", "on dark_red", "on purple4")


def type_letters(mission: Mission) -> dict[str, str]:
    """One distinct letter per robot type: the first of its name not taken yet."""
    out: dict[str, str] = {}
    for name in sorted(mission.robot_types):
        for ch in name.lower() + "abcdefghijklmnopqrstuvwxyz":
            if ch.isalpha() and ch not in out.values():
                out[name] = ch
                break
    return out


class Grid:
    """Metres to character cells for an arena drawn in at most `cols` x `rows`."""

    def __init__(self, width: float, height: float, cols: int, rows: int) -> None:
        self.s = max(width / max(cols, 1), height / max(2 * rows, 1), 1e-9)
        self.cols = max(1, min(cols, math.ceil(width / self.s - 1e-9)))
        self.rows = max(1, min(rows, math.ceil(height / (2 * self.s) - 1e-9)))

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(column, row) of a point; row 0 is the top (the arena's largest y)."""
        c = min(self.cols - 1, max(0, int(x / self.s)))
        r = min(self.rows - 1, max(0, self.rows - 1 - int(y / (2 * self.s))))
        return c, r


def arena_map(state: "MissionState", cols: int, rows: int, selected: str = "") -> Text:
    """The arena in at most `cols` x `rows` characters, then a legend line."""
    m = state.mission
    a = m.arena
    g = Grid(a.width, a.height, cols, rows)
    chars = [[" "] * g.cols for _ in range(g.rows)]
    styles = [["on grey11"] * g.cols for _ in range(g.rows)]

    def put(x: float, y: float, ch: str, style: str) -> None:
        c, r = g.cell(x, y)
        chars[r][c], styles[r][c] = ch, style

    def fill(xmin: float, ymin: float, xmax: float, ymax: float, ch: str, style: str) -> None:
        c0, r1 = g.cell(xmin, ymin)
        c1, r0 = g.cell(xmax, ymax)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                chars[r][c], styles[r][c] = ch, style

    for i, z in enumerate(a.zones):
        rc = z.rect
        fill(rc.xmin, rc.ymin, rc.xmax, rc.ymax, "·", ZONE_STYLES[i % len(ZONE_STYLES)])
        cx, cy = rc.center
        put(cx, cy, z.id[:1], "bold white " + ZONE_STYLES[i % len(ZONE_STYLES)])
    for rc in a.obstacles:
        fill(rc.xmin, rc.ymin, rc.xmax, rc.ymax, "█", "grey50")
    for ch in a.chargers:
        put(*ch.pos, "+", "bold green")
    boxes = {b.id for b in m.boxes}
    for oid, (x, y, held) in state.objects.items():
        if not held:
            put(x, y, "■" if oid in boxes else "•",
                "bold yellow" if oid in boxes else "bold magenta")
    letters = type_letters(m)
    for rid, r in state.robots.items():
        if r.alive is False:
            put(r.x, r.y, "✖", "bold red")
            continue
        letter = letters[r.type]
        working = r.state in ("executing", "travelling") and bool(r.task)
        style = "bold red" if r.stopped else ROBOT_STYLE.get(r.state, "white")
        put(r.x, r.y, letter.upper() if working else letter, style)
    if selected in state.robots:
        r = state.robots[selected]
        put(r.x, r.y, "@", "bold black on white")
    out = Text()
    pad = " " * max(0, (cols - g.cols) // 2)  # (centred in its panel)
    for row_chars, row_styles in zip(chars, styles):
        out.append(pad)
        for ch, st in zip(row_chars, row_styles):
            out.append(ch, st)
        out.append("\n")
    out.append(legend(m, letters))
    return out


def legend(mission: Mission, letters: dict[str, str]) -> Text:
    kinds = "  ".join(f"{letters[t]} {t}" for t in sorted(letters))
    return Text.assemble(kinds, "  (capital: working)  ", ("■", "bold yellow"), " box  ",
                         ("•", "bold magenta"), " item  ", ("+", "bold green"), " charger  ",
                         ("█", "grey50"), " obstacle  ", ("✖", "bold red"), " dead")

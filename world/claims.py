"""One coalition at a time on a task: the world's arbitration of commands (docs/world.md).

Robots settle among themselves which coalition does a task (docs/protocol.md §15.6, the crossing
rule), but only as fast as their messages travel: on a starved machine two robots that each
awarded themselves the same task a second apart heard of each other only after both had started,
and the task was worked twice for seconds. The world is where the work physically happens, so it
holds the line there: a command that works a task for one coalition is refused while robots of
another coalition are still on that task, unless the newcomer's coalition includes every one of
them (a coalition formed anew with the same robots, or grown from the old one, takes over).

Each robot's body remembers the coalition its last adopted command served; a robot that stops,
is retired or takes another task leaves its claim. Commands without a coalition (parking, the
launcher's alights, agents older than protocol 1.2) and the commands that only let go (stop,
release, alight, undock) are never refused here.
"""

from __future__ import annotations

from collections.abc import Iterable

from protocol.messages import RELEASING_KINDS, Command

from .bodies import RobotBody

HELD = "held by coalition"  # in every claim refusal's reason (counted apart by the world)


def refusal(rb: RobotBody, cmd: Command, robots: Iterable[RobotBody]) -> str | None:
    """Why `cmd` from `rb` may not be adopted now (another coalition holds its task), or None."""
    if not cmd.task or not cmd.coalition or cmd.kind in RELEASING_KINDS:
        return None
    members = set(cmd.members) | {rb.id}
    holders = sorted((o.id, o.coalition) for o in robots
                     if o is not rb and not o.retired and o.task == cmd.task
                     and o.coalition and o.coalition != cmd.coalition)
    outside = [(r, c) for r, c in holders if r not in members]
    if not outside:
        return None
    names = ", ".join(r for r, _ in outside)
    return f"task {cmd.task} {HELD} {outside[0][1]} ({names})"

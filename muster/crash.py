"""What a killed robot's body does: it stops where it is and drops what it holds.

A SIGKILLed agent can no longer command its body, but the world would go on executing its last
command (a dead pusher would keep pushing, a dead carrier keep its item). `muster sim` kills the
body too (muster/sim/kinematic.py `kill`); the launcher, `muster kill` and `muster revive` do the
same to the real world with fault messages (docs/world.md, Faults): `stop_body` on the kill and,
when it held an item, `displace` of the item to where the robot stands (it falls out of the
gripper there); `resume_body` when the robot is revived (its new agent then commands it).
"""

from __future__ import annotations

from protocol.messages import Fault, WorldState


def crash_faults(robot: str, ws: WorldState | None) -> list[Fault]:
    """The faults that make `robot`'s body behave as crashed, given the latest world state."""
    faults = [Fault(kind="stop_body", target=robot)]
    rs = next((r for r in ws.robots if r.id == robot), None) if ws is not None else None
    if rs is not None and rs.carrying:
        faults.append(Fault(kind="displace", target=rs.carrying, x=rs.x, y=rs.y))
    return faults


def revive_faults(robot: str) -> list[Fault]:
    return [Fault(kind="resume_body", target=robot)]

"""Snapshots: what this robot believes, for a peer that (re)starts (`get snapshot/<id>`), and
how it takes in the peers' snapshots at its own start and after a link cut: achievements and
starts (world facts), and the live coalitions it does not know, with the conflict rule where
two took one task while they could not hear each other. Part of the decision core
(agent.core).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from protocol.messages import Member, Snapshot, TaskBelief

from .coalition import Coalition, robot_sort_key

if TYPE_CHECKING:
    from .core import DecisionCore


def snapshot(k: "DecisionCore") -> Snapshot:
    """This robot's beliefs, for a restarted peer (`get snapshot/*`)."""
    tasks = []
    for tid, ts in k.b.tasks.items():
        c = k.b.live_coalition(tid)
        state = "achieved" if ts.achieved else (c.state if c else "free")
        coalition = tuple(Member(robot=r, role=role, cost=min(c.costs.get(r, 0.0), 1e8))
                          for r, role in sorted(c.members.items())) if c else ()
        tasks.append(TaskBelief(task=tid, state=state, auction_id=c.auction_id if c else "",
                                coalition=coalition, start=max(-1.0, ts.started_at),
                                end=max(-1.0, ts.achieved_at), reqno=max(0, ts.reqno_hint)))
    return Snapshot(node=k.me, role="agent", time=max(0.0, k.now), tasks=tuple(tasks),
                    alive=tuple(sorted(k.b.alive)), status=(k.heartbeat.status(),))


def back_in(k: "DecisionCore", node: str, tb: TaskBelief) -> bool:
    """`node`, counted lost while in coalition `tb.auction_id`, is back and its own snapshot
    says it still works that task (its link was cut, not its life): the coalition is revived
    where it had ended, or the member put back where it lives on."""
    lost = k.keeper.lost_from
    if node not in lost.get(tb.auction_id, ()) or node not in k.b.alive \
            or tb.state not in ("assembling", "executing"):
        return False
    lost[tb.auction_id].discard(node)
    c = k.b.coalitions.get(tb.auction_id)
    if c is None or not c.live:
        k.b.ended.discard(tb.auction_id)
        return True
    role = next(m.role for m in tb.coalition if m.robot == node)
    c.members[node] = role
    if c.state == "short" and c.complete(k.required(c.task)):
        c.move("assembling", k.now)
    k.b.version += 1
    k.cls.touch(c.task)
    return False  # it lives on, with its member back: nothing to add


def merge(k: "DecisionCore", snap: Snapshot) -> None:
    """Take in a peer's snapshot."""
    b = k.b
    for tb in snap.tasks:
        if tb.task not in b.tasks:
            continue
        ts = b.tasks[tb.task]
        if tb.state == "achieved":
            if b.mark_achieved(tb.task, tb.end if tb.end >= 0 else k.now):
                k.cls.touch_achieved(tb.task)
            continue
        if tb.start >= 0 and ts.started_at < 0:
            ts.started_at = tb.start
            b.version += 1  # (a world fact: plans and their deviations read it)
        members = {m.robot: m.role for m in tb.coalition if m.robot != k.me}
        if not (tb.auction_id and members and snap.role == "agent"):
            continue
        if b.known_coalition(tb.auction_id):
            if not back_in(k, snap.node, tb):
                continue  # a coalition we know ended is not revived from a stale view
            members = {r: ro for r, ro in members.items() if r in b.alive}
        held = b.live_coalition(tb.task)
        if held is not None and tb.state not in ("assembling", "executing"):
            continue
        state = tb.state if tb.state in ("assembling", "executing", "short") else "assembling"
        c = Coalition(tb.task, tb.auction_id, leader=min(members, key=robot_sort_key),
                      members=members, costs={m.robot: m.cost for m in tb.coalition},
                      formed_at=k.now, since=k.now)
        c.move(state, k.now)  # (executing: its time limit counts from now, not never)
        if held is not None:
            # Two coalitions took the task while we could not hear each other (a cut): the
            # award-crossing rule decides, as every robot that hears both decides; the
            # loser withdraws (left alone, both went on working the task together).
            if k.keeper.conflict_key(c) >= k.keeper.conflict_key(held):
                continue  # ours stands: theirs withdraws when they see it
            k.keeper.disband(held, reason="withdrawn", announce=k.me in held.members)
        b.coalitions[tb.auction_id] = c
        b.version += 1  # the coalition indexes are rebuilt from the version
        k.cls.touch(tb.task)
    for st in snap.status:
        b.update_peer(st, k.now)

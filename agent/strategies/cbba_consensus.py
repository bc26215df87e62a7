"""CBBA's phase 2, the consensus (Choi, Brunet and How, "Consensus-Based Decentralized Auctions
for Robust Task Allocation", IEEE T-RO 25(4), 2009, §IV-B and its Table I), kept pure so that
every case of the rule table can be checked by hand (agent.strategies.cbba runs it).

Each robot i keeps, per item j, the winning bid y_ij (0: nobody) and the winner z_ij (NONE:
nobody), and per robot m the time stamp s_im of the latest information it has from m. On a
message from robot k (the sender) with y_k, z_k, s_k, robot i (the receiver) takes one of
three actions per item (§IV-B): "update" (y_ij = y_kj, z_ij = z_kj), "reset" (y_ij = 0,
z_ij = NONE) or "leave" (nothing), by the table below (m, n: robots other than i and k; the
default, where a row names no condition, is "leave"):

    z_kj (sender)  z_ij (receiver)  action
    k              i                if y_kj > y_ij: update
                   k                update
                   m                if s_km > s_im or y_kj > y_ij: update
                   NONE             update
    i              i                leave
                   k                reset
                   m                if s_km > s_im: reset
                   NONE             leave
    m              i                if s_km > s_im and y_kj > y_ij: update
                   k                if s_km > s_im: update, else reset
                   m                if s_km > s_im: update
                   n                if s_km > s_im and s_kn > s_in: update
                                    if s_km > s_im and y_kj > y_ij: update
                                    if s_kn > s_in and s_im > s_km: reset
                   NONE             if s_km > s_im: update
    NONE           i                leave
                   k                update
                   m                if s_km > s_im: update
                   NONE             leave

The table is the paper's as published; it was checked entry by entry (all 17) against a public
port of the authors' reference implementation, which agrees but for one detail of entry 12
(sender m, receiver n): on s_kn > s_in it updates when s_km >= s_im, where the published table
asks s_km > s_im and resets when s_im > s_km; here, as published, equal stamps leave.

"y_kj > y_ij" is the sender's bid outbidding the receiver's; equal bids go to the lower robot
(the paper breaks ties by agent index; here protocol.order's robot number). Time stamps
(§IV-B): s_ik = the time of the message, s_im = max(s_im, s_km) for every other m, applied
after the table (the table compares the stamps as they were before the message).

After the consensus, the bundle is released from its first outbid item on (§IV-B eq. (7)):
n_bar = min{n : z_i,b_in != i}; the items after it are reset (y = 0, z = NONE), since their
bids were made assuming the items before them, and the bundle keeps b_i1 .. b_i,n_bar-1. One
deviation: an item after n_bar that the consensus already gave another robot keeps that
robot's bid (eq. (7) resets it too, forgetting a bid that beat ours; its winner would resend it).
"""

from __future__ import annotations

from collections.abc import Sequence

NONE = -1  # z_ij: no winner (y_ij is then 0)
UPDATE, RESET, LEAVE = "update", "reset", "leave"


def outbids(y_k: float, z_k: int, y_i: float, z_i: int) -> bool:
    """The bid y_k of robot z_k beats y_i of z_i: higher, or equal and the lower robot."""
    return y_k > y_i or (y_k == y_i and z_k != NONE and (z_i == NONE or z_k < z_i))


def rule(i: int, k: int, y_k: float, z_k: int, y_i: float, z_i: int,
         s_k: Sequence[float], s_i: Sequence[float]) -> str:
    """The action of Table I for one item: receiver i, sender k, their bids and winners for
    it, and their time stamp vectors (indexed by robot)."""
    better = outbids(y_k, z_k, y_i, z_i)

    def newer(m: int) -> bool:  # s_km > s_im: the sender heard from m more recently
        return s_k[m] > s_i[m]

    if z_k == k:
        if z_i == i:
            return UPDATE if better else LEAVE
        if z_i == k or z_i == NONE:
            return UPDATE
        return UPDATE if newer(z_i) or better else LEAVE
    if z_k == i:
        if z_i == k:
            return RESET
        if z_i not in (i, NONE):
            return RESET if newer(z_i) else LEAVE
        return LEAVE
    if z_k == NONE:
        if z_i == k:
            return UPDATE
        if z_i not in (i, NONE):
            return UPDATE if newer(z_i) else LEAVE
        return LEAVE
    m = z_k  # the sender believes a third robot m wins
    if z_i == i:
        return UPDATE if newer(m) and better else LEAVE
    if z_i == k:
        return UPDATE if newer(m) else RESET
    if z_i == m or z_i == NONE:
        return UPDATE if newer(m) else LEAVE
    n = z_i
    if newer(m) and (newer(n) or better):
        return UPDATE
    if newer(n) and s_i[m] > s_k[m]:
        return RESET
    return LEAVE


def consensus(i: int, k: int, now: float, y_k: Sequence[float], z_k: Sequence[int],
              s_k: Sequence[float], y_i: list[float], z_i: list[int], s_i: list[float]
              ) -> bool:
    """Apply robot k's message to robot i's vectors in place (Table I, then the time
    stamps); True when some y_ij or z_ij changed."""
    changed = False
    for j in range(len(y_i)):
        if y_k[j] == y_i[j] and z_k[j] == z_i[j]:
            continue  # (every action leaves an item both believe alike as it is)
        act = rule(i, k, y_k[j], z_k[j], y_i[j], z_i[j], s_k, s_i)
        new = (y_k[j], z_k[j]) if act == UPDATE else (0.0, NONE) if act == RESET else None
        if new is not None and new != (y_i[j], z_i[j]):
            y_i[j], z_i[j] = new
            changed = True
    for m in range(len(s_i)):
        s_i[m] = now if m == k else max(s_i[m], s_k[m])
    return changed


def release(i: int, bundle: list[int], y_i: list[float], z_i: list[int]) -> list[int]:
    """Eq. (7): the bundle up to its first item robot i no longer wins; the items after that
    one are reset (their bids assumed the items before them). Returns the items dropped."""
    lost = next((n for n, j in enumerate(bundle) if z_i[j] != i), None)
    if lost is None:
        return []
    dropped = bundle[lost:]
    for j in bundle[lost + 1:]:
        if z_i[j] == i:
            y_i[j], z_i[j] = 0.0, NONE
    del bundle[lost:]
    return dropped

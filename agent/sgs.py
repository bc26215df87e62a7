"""Serial schedule generation over pooled resources, with forward-backward improvement.

This is the look-ahead behind a DPTSS rough schedule when robots within a type are
interchangeable (zero travel): it estimates when every eligible task will start and finish
given the robots alive, the tasks already in execution and the precedence arcs. Pure functions
on integer-indexed jobs; times are floats (sim seconds).

References: the serial SGS and priority rules (Kolisch 1996), regret-based biased random sampling
(Drexl 1991), and forward-backward improvement / justification (Valls, Ballestín and Quintanilla
2005; Tormos and Lova 2001).
"""

from __future__ import annotations

import random
from bisect import bisect_right
from dataclasses import dataclass

Demand = tuple[tuple[int, int], ...]  # (pool index, robots needed)
EPS = 1e-9


@dataclass(frozen=True)
class Job:
    dur: float
    dem: Demand
    preds: tuple[int, ...]  # indices of jobs in the same problem
    release: float  # earliest start


@dataclass(frozen=True)
class Problem:
    jobs: tuple[Job, ...]
    caps: tuple[int, ...]  # robots per pool
    t0: float
    fixed: tuple[tuple[float, float, Demand], ...] = ()  # reservations (start, end, demand)

    def succs(self) -> list[list[int]]:
        out: list[list[int]] = [[] for _ in self.jobs]
        for j, job in enumerate(self.jobs):
            for p in job.preds:
                out[p].append(j)
        return out


class Infeasible(ValueError):
    """A job needs more robots of a pool than the pool has."""


class Profile:
    """Piecewise-constant use of each pool: `use[i]` holds on [times[i], times[i+1])."""

    __slots__ = ("caps", "times", "use")

    def __init__(self, caps: tuple[int, ...], t0: float):
        self.caps = caps
        self.times = [t0]
        self.use = [[0] * len(caps)]

    def _split(self, t: float) -> int:
        """Index of the segment starting exactly at t (creating it)."""
        i = bisect_right(self.times, t) - 1
        if i >= 0 and abs(self.times[i] - t) <= EPS:
            return i
        if i < 0:  # before the origin: prepend an empty segment
            self.times.insert(0, t)
            self.use.insert(0, [0] * len(self.caps))
            return 0
        self.times.insert(i + 1, t)
        self.use.insert(i + 1, list(self.use[i]))
        return i + 1

    def add(self, start: float, end: float, dem: Demand) -> None:
        if end - start <= EPS or not dem:
            return
        a = self._split(start)
        b = self._split(end)
        for seg in range(a, b):
            u = self.use[seg]
            for k, n in dem:
                u[k] += n

    def earliest(self, es: float, dur: float, dem: Demand) -> float:
        """Earliest t >= es at which `dem` fits for `dur` seconds."""
        if dur <= EPS or not dem:
            return es
        caps, times, use = self.caps, self.times, self.use
        for k, n in dem:
            if n > caps[k]:
                raise Infeasible(f"pool {k}: need {n}, have {caps[k]}")
        t = es
        n_seg = len(times)
        while True:
            i = bisect_right(times, t + EPS) - 1
            if i < 0:
                i = 0
            end = t + dur - EPS
            j = i
            clash = -1
            while j < n_seg and (j == i or times[j] < end):
                u = use[j]
                for k, n in dem:
                    if u[k] + n > caps[k]:
                        clash = j
                        break
                if clash >= 0:
                    break
                j += 1
            if clash < 0:
                return t
            # The last segment extends forever with the same use: it cannot clash unless the
            # demand exceeds capacity, checked above; so clash + 1 exists.
            t = times[clash + 1]


def serial_sgs(prob: Problem, order: list[int]) -> list[float]:
    """Schedule jobs in `order` (precedence-feasible) each at its earliest feasible start."""
    prof = Profile(prob.caps, prob.t0)
    for s, e, dem in prob.fixed:
        prof.add(max(s, prob.t0), e, dem)
    jobs = prob.jobs
    start = [0.0] * len(jobs)
    finish = [0.0] * len(jobs)
    for j in order:
        job = jobs[j]
        es = job.release
        for p in job.preds:
            if finish[p] > es:
                es = finish[p]
        t = prof.earliest(es, job.dur, job.dem)
        start[j] = t
        finish[j] = t + job.dur
        prof.add(t, t + job.dur, job.dem)
    return start


def makespan(prob: Problem, start: list[float]) -> float:
    end = prob.t0
    for j, job in enumerate(prob.jobs):
        end = max(end, start[j] + job.dur)
    for _, e, _ in prob.fixed:
        end = max(end, e)
    return end


def justify(prob: Problem, start: list[float], succs: list[list[int]]) -> list[float]:
    """Forward-backward improvement: right-justify every job (latest order first), then
    left-justify in the order of the right-justified starts. Never lengthens the schedule."""
    return Justifier(prob, succs).justify(start)


class Justifier:
    """`justify` for many schedules of one problem: the mirrored jobs and the topological rank
    are worked out once (a search justifies every schedule it decodes)."""

    __slots__ = ("prob", "rev_jobs", "rank")

    def __init__(self, prob: Problem, succs: list[list[int]]):
        self.prob = prob
        # Backward pass in mirrored time tau = ms - t: successors become predecessors.
        self.rev_jobs = tuple(Job(j.dur, j.dem, tuple(succs[i]), 0.0)
                              for i, j in enumerate(prob.jobs))
        # Ties (zero-duration jobs) fall back on a topological rank so both lists stay
        # precedence-feasible: successors first going backward, predecessors first going
        # forward.
        rank = [0] * len(prob.jobs)
        for i, j in enumerate(topo_order(prob)):
            rank[j] = i
        self.rank = rank

    def justify(self, start: list[float]) -> list[float]:
        prob = self.prob
        n = len(prob.jobs)
        if n == 0:
            return start
        ms = makespan(prob, start)
        jobs, rank = prob.jobs, self.rank
        # The fixed reservations and the release times become a mirrored profile and
        # deadlines.
        rev_fixed = tuple((ms - e, ms - s, d) for s, e, d in prob.fixed)
        rev = Problem(self.rev_jobs, prob.caps, 0.0, rev_fixed)
        by_finish = sorted(range(n), key=lambda j: (-(start[j] + jobs[j].dur), -start[j],
                                                    -rank[j]))
        rstart = serial_sgs(rev, by_finish)
        back = [ms - (rstart[j] + jobs[j].dur) for j in range(n)]
        if any(back[j] < jobs[j].release - EPS for j in range(n)):
            return start  # the mirrored pass broke a release time: keep what we had
        fwd = serial_sgs(prob, self.start_order(back))
        return fwd if makespan(prob, fwd) <= ms + EPS else start

    def start_order(self, start: list[float]) -> list[int]:
        """The jobs by start (topological rank on ties): a precedence-feasible activity list
        that the serial SGS decodes to this schedule or an earlier one, when left-justified."""
        rank = self.rank
        return sorted(range(len(start)), key=lambda j: (start[j], rank[j]))


def latest_finish(prob: Problem, succs: list[list[int]]) -> list[float]:
    """LFT priority values: latest finish times of a resource-free backward pass."""
    n = len(prob.jobs)
    est = [0.0] * n
    for j in topo_order(prob):
        job = prob.jobs[j]
        est[j] = max([job.release] + [est[p] + prob.jobs[p].dur for p in job.preds])
    horizon = max((est[j] + prob.jobs[j].dur for j in range(n)), default=prob.t0)
    lft = [horizon] * n
    for j in reversed(topo_order(prob)):
        for s in succs[j]:
            lft[j] = min(lft[j], lft[s] - prob.jobs[s].dur)
    return lft


def topo_order(prob: Problem) -> list[int]:
    n = len(prob.jobs)
    indeg = [len(j.preds) for j in prob.jobs]
    succs = prob.succs()
    ready = [j for j in range(n) if indeg[j] == 0]
    out: list[int] = []
    while ready:
        j = ready.pop()
        out.append(j)
        for s in succs[j]:
            indeg[s] -= 1
            if indeg[s] == 0:
                ready.append(s)
    return out


def activity_list(prob: Problem, prio: list[float], succs: list[list[int]],
                  rng: random.Random | None = None) -> list[int]:
    """A precedence-feasible order taking the smallest priority value first; with `rng`, a
    regret-based biased random choice among the eligible jobs instead."""
    n = len(prob.jobs)
    indeg = [len(j.preds) for j in prob.jobs]
    eligible = [j for j in range(n) if indeg[j] == 0]
    out: list[int] = []
    while eligible:
        if rng is None:
            pick = min(eligible, key=lambda j: (prio[j], j))
        else:
            worst = max(prio[j] for j in eligible)
            weights = [worst - prio[j] + 1.0 for j in eligible]
            pick = rng.choices(eligible, weights=weights)[0]
        eligible.remove(pick)
        out.append(pick)
        for s in succs[pick]:
            indeg[s] -= 1
            if indeg[s] == 0:
                eligible.append(s)
    return out


def improve(prob: Problem, passes: int, seed: int, lower_bound: float | None = None,
            patience: int = 150) -> tuple[list[float], float]:
    """Best schedule found by the LFT list plus `passes` biased samples, each justified.

    Deterministic for a seed, so every robot with the same beliefs finds the same schedule.
    Stops early when the makespan reaches `lower_bound`, or after `patience` passes (at least
    half of `passes`) without improvement.
    """
    succs = prob.succs()
    lft = latest_finish(prob, succs)
    just = Justifier(prob, succs)
    best = just.justify(serial_sgs(prob, activity_list(prob, lft, succs)))
    best_ms = makespan(prob, best)
    rng = random.Random(seed)
    stale = 0
    for _ in range(passes):
        if lower_bound is not None and best_ms <= lower_bound + EPS:
            break
        if stale >= max(patience, passes // 2):
            break  # no better schedule in a long while: stop searching
        cand = just.justify(serial_sgs(prob, activity_list(prob, lft, succs, rng)))
        ms = makespan(prob, cand)
        if ms < best_ms - EPS:
            best, best_ms, stale = cand, ms, 0
        else:
            stale += 1
    return best, best_ms


def critical_path_bound(prob: Problem) -> float:
    """Resource-free lower bound on the makespan (precedence and release times only)."""
    n = len(prob.jobs)
    fin = [0.0] * n
    for j in topo_order(prob):
        job = prob.jobs[j]
        fin[j] = max([job.release] + [fin[p] for p in job.preds]) + job.dur
    end = max(fin, default=prob.t0)
    for _, e, _ in prob.fixed:
        end = max(end, e)
    return end

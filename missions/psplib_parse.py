"""Reading PSPLIB's single-mode `.sm` format (Kolisch & Sprecher; ProGen output), strictly.

Sections used: the header counts (jobs, horizon, resources), PROJECT INFORMATION (for the
MPM critical path), PRECEDENCE RELATIONS, REQUESTS/DURATIONS and RESOURCEAVAILABILITIES. Every
problem names the file and line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .errors import MissionError, Problem


@dataclass(frozen=True)
class PsplibInstance:
    name: str  # file stem, e.g. "j301_1"
    jobs: tuple[int, ...]  # 1..N, including the dummy source (1) and sink (N)
    durations: dict[int, int]
    successors: dict[int, tuple[int, ...]]
    demands: dict[int, tuple[int, ...]]  # per job, one demand per resource
    capacities: tuple[int, ...]
    resources: tuple[str, ...]  # "R1", "R2", ...
    horizon: int = 0
    mpm_time: int | None = None  # critical path length given in PROJECT INFORMATION
    source: str = ""

    def predecessors(self) -> dict[int, tuple[int, ...]]:
        preds: dict[int, list[int]] = {j: [] for j in self.jobs}
        for j in self.jobs:
            for s in self.successors[j]:
                preds[s].append(j)
        return {j: tuple(sorted(p)) for j, p in preds.items()}


def parse_sm(path: str | Path) -> PsplibInstance:
    """Parse a PSPLIB .sm file; MissionError (file, line, reason) on any problem."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except IsADirectoryError:
        raise MissionError([Problem(name, "file", "is a directory, expected a .sm file")]) from None
    except OSError as exc:
        raise MissionError([Problem(name, "file", f"cannot read: {exc.strerror or exc}")]) from None
    return parse_sm_text(text, name=Path(path).stem, source=name)


class _Parser:
    def __init__(self, text: str, source: str):
        self.lines = text.splitlines()
        self.source = source
        self.problems: list[Problem] = []

    def fail(self, n: int, message: str) -> None:
        self.problems.append(Problem(self.source, f"line {n + 1}", message))

    def find(self, pattern: str) -> int | None:
        rx = re.compile(pattern)
        return next((i for i, line in enumerate(self.lines) if rx.search(line)), None)

    def header_int(self, label: str, pattern: str) -> int | None:
        i = self.find(pattern)
        if i is None:
            self.problems.append(Problem(self.source, "file", f"missing '{label}' line: is this a "
                                         "PSPLIB single-mode (.sm) file?"))
            return None
        m = re.search(r":\s*(\d+)", self.lines[i])
        if m is None:
            self.fail(i, f"expected '{label}: <integer>'")
            return None
        return int(m.group(1))

    def rows(self, title: str, skip: int) -> list[tuple[int, list[int]]]:
        """Integer rows of the section starting at `title`, until a '*' rule or a blank."""
        i = self.find("^" + re.escape(title))
        if i is None:
            self.problems.append(Problem(self.source, "file", f"missing section {title}"))
            return []
        out = []
        for n in range(i + 1 + skip, len(self.lines)):
            line = self.lines[n]
            if line.startswith("*") or not line.strip():
                break
            try:
                out.append((n, [int(x) for x in line.split()]))
            except ValueError:
                self.fail(n, f"expected integers in {title}, got {line.strip()!r}")
        return out


def parse_sm_text(text: str, name: str = "instance", source: str = "<string>") -> PsplibInstance:
    """Parse .sm text; `name` becomes the instance name, `source` names it in messages."""
    p = _Parser(text, source)
    njobs = p.header_int("jobs (incl. supersource/sink )", r"^jobs \(incl")
    horizon = p.header_int("horizon", r"^horizon")
    resources = _resources(p)
    mpm = _mpm(p)
    jobs = tuple(range(1, (njobs or 0) + 1))
    succ = _precedence(p, jobs)
    durations, demands = _requests(p, jobs, len(resources))
    caps = p.rows("RESOURCEAVAILABILITIES:", 1)
    capacities: tuple[int, ...] = ()
    if caps:
        n, values = caps[0]
        if len(values) != len(resources):
            p.fail(n, f"expected {len(resources)} capacities, got {len(values)}")
        capacities = tuple(values)
    if p.problems:
        raise MissionError(p.problems)
    return PsplibInstance(name=name, jobs=jobs, durations=durations, successors=succ,
                          demands=demands, capacities=capacities, resources=resources,
                          horizon=horizon or 0, mpm_time=mpm, source=source)


def _resources(p: _Parser) -> tuple[str, ...]:
    i = p.find(r"^jobnr\.\s+mode\s+duration")
    if i is None:
        p.problems.append(Problem(p.source, "file", "missing REQUESTS/DURATIONS header "
                                  "'jobnr. mode duration R 1 ...'"))
        return ()
    columns = p.lines[i].split("duration", 1)[1]
    names = tuple(a + b for a, b in re.findall(r"([RND])\s*(\d+)", columns))
    if any(not r.startswith("R") for r in names):
        p.fail(i, "only renewable resources (R) are supported; this instance has "
                  f"{', '.join(r for r in names if not r.startswith('R'))}")
    return names


def _mpm(p: _Parser) -> int | None:
    i = p.find(r"^PROJECT INFORMATION")
    if i is None or i + 2 >= len(p.lines):
        return None
    header, values = p.lines[i + 1].split(), p.lines[i + 2].split()
    if "MPM-Time" in header and len(values) == len(header):
        try:
            return int(values[header.index("MPM-Time")])
        except ValueError:
            return None
    return None


def _precedence(p: _Parser, jobs: tuple[int, ...]) -> dict[int, tuple[int, ...]]:
    succ: dict[int, tuple[int, ...]] = {}
    for n, row in p.rows("PRECEDENCE RELATIONS:", 1):
        if len(row) < 3 or len(row) != 3 + row[2]:
            p.fail(n, "expected 'jobnr modes nsucc successor...' with nsucc successors")
            continue
        job, modes, succs = row[0], row[1], tuple(row[3:])
        if modes != 1:
            p.fail(n, f"job {job} has {modes} modes: only single-mode (.sm) instances are "
                      "supported")
        bad = [s for s in succs if s not in jobs]
        if job not in jobs or bad:
            p.fail(n, f"job number out of 1..{len(jobs)}: {[job] if job not in jobs else bad}")
            continue
        if job in succ:
            p.fail(n, f"job {job} listed twice")
        succ[job] = succs
    for j in jobs:
        if j not in succ:
            p.problems.append(Problem(p.source, "PRECEDENCE RELATIONS", f"no row for job {j}"))
    return succ


def _requests(p: _Parser, jobs: tuple[int, ...], nres: int
              ) -> tuple[dict[int, int], dict[int, tuple[int, ...]]]:
    durations: dict[int, int] = {}
    demands: dict[int, tuple[int, ...]] = {}
    for n, row in p.rows("REQUESTS/DURATIONS:", 2):
        if len(row) != 3 + nres:
            p.fail(n, f"expected 'jobnr mode duration' and {nres} demands, got {len(row)} numbers")
            continue
        job = row[0]
        if job not in jobs:
            p.fail(n, f"job number {job} out of 1..{len(jobs)}")
            continue
        if row[2] < 0 or any(d < 0 for d in row[3:]):
            p.fail(n, f"job {job}: negative duration or demand")
        durations[job], demands[job] = row[2], tuple(row[3:])
    for j in jobs:
        if j not in durations:
            p.problems.append(Problem(p.source, "REQUESTS/DURATIONS", f"no row for job {j}"))
    return durations, demands

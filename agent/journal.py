"""A robot's journal: every batch of events its core was fed, to replay the core offline.

The core is sans-IO and deterministic, so what it was fed is all it takes to rebuild it, belief
by belief, after a run that went wrong (`muster agent --journal FILE`, `muster up --journal`).
A journal is a stream of pickled `(wall, batch)` records, flushed after each batch so a killed
process leaves every batch it had acted on. It is written and read by muster itself only:
pickle is not for files from elsewhere.
"""

from __future__ import annotations

import pickle
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import BinaryIO

from missions.model import Mission

from .core import DecisionCore
from .events import Action, Event, Start


class JournalWriter:
    """Appends the batches fed to a core to `path` (created with its parents)."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO = path.open("ab")

    def write(self, wall: float, batch: Sequence[Event]) -> None:
        pickle.dump((wall, list(batch)), self._file, protocol=pickle.HIGHEST_PROTOCOL)
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_journal(path: Path) -> Iterator[tuple[float, list[Event]]]:
    """The `(wall, batch)` records of a journal, in order; a record cut short by a kill ends
    the stream."""
    with path.open("rb") as f:
        while True:
            try:
                yield pickle.load(f)
            except (EOFError, pickle.UnpicklingError):
                return


def replay(mission: Mission, robot: str, strategy: str,
           batches: Iterator[tuple[float, list[Event]]]
           ) -> Iterator[tuple[float, list[Event], list[Action], DecisionCore]]:
    """Feed a fresh core the journal's batches; yields each batch with the actions it gave and
    the core right after it (inspect `core.b` for the beliefs). A batch with a `Start` begins a
    new life (a revived robot appends to the same journal) and so a new core."""
    core = DecisionCore(mission, robot, strategy)
    for wall, batch in batches:
        if core.started and any(isinstance(ev, Start) for ev in batch):
            core = DecisionCore(mission, robot, strategy)
        yield wall, batch, core.handle_many(batch), core

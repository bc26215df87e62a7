"""Memos shared by the decision cores of one process (`muster sim` runs many over one mission).

Keyed by the mission object, not its id string: tests and tools load many missions, some under
one id. The object is kept with its memo, so that its `id()` cannot be reused while the memo
lives; only the few most recent missions keep theirs.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

from missions.model import Mission

MISSIONS_KEPT = 4


class MissionMemo:
    """One dict per mission object, for the MISSIONS_KEPT missions seen last."""

    def __init__(self, factory: type[dict] = dict):
        self._factory = factory
        self._by_mission: OrderedDict[int, tuple[Mission, Any]] = OrderedDict()

    def of(self, mission: Mission) -> Any:
        entry = self._by_mission.get(id(mission))
        if entry is None or entry[0] is not mission:
            entry = self._by_mission[id(mission)] = (mission, self._factory())
            while len(self._by_mission) > MISSIONS_KEPT:
                self._by_mission.popitem(last=False)
        return entry[1]

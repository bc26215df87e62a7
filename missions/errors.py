"""Mission file errors: every problem names the file, where in it, and what was expected."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Problem:
    file: str  # path as given by the user
    where: str  # e.g. "tasks[3] (id 'push-1').reqno" or "robot_types.gripper.speed"
    message: str  # what is wrong and what is expected

    def __str__(self) -> str:
        return f"{self.file}: {self.where}: {self.message}"


class MissionError(Exception):
    """One or more problems in a mission file (or PSPLIB instance); str() lists them all."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

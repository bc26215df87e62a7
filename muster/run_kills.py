"""`muster up --kill ROBOT@SECONDS`: each robot SIGKILLed at its sim time, and what followed timed.

A kill is applied at the first supervision step at or past its world time: SIGKILL to the
robot's process group (a revived robot's new pid from pids.json), crash faults so that its body
stops and drops what it holds (`muster.crash`), `robot_killed` into the monitor's log (the
monitor cannot know a death was injected). Afterwards the launcher's watch tells when the
others saw it dead (its token lost) and when one of the tasks it held was awarded to others;
the summary reports both (`muster.run_summary.KillRecord`).
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable

from monitor.events import append_event, event
from protocol.zenoh_bus import ZenohBus

from .children import Child, signal_group
from .crash import crash_faults
from .progress import LiveApp, ProgressLines
from .run_summary import KillRecord
from .rundir import RunDir
from .watch import RunWatch


class KillSchedule:
    """The run's kills, in time order; `records` fills in as they are applied and observed."""

    def __init__(self, records: list[KillRecord], rd: RunDir, say: Callable[[str], None]):
        self.records = records
        self.rd = rd
        self.say = say

    def apply_due(self, w: RunWatch, bus: ZenohBus, progress: ProgressLines | LiveApp | None,
                  children: dict[str, Child]) -> None:
        """Kill every robot whose time has come (at world time `w.now()`)."""
        now = w.now()
        for k in self.records:
            if k.done or now < k.at:
                continue
            info = self.rd.read_table().processes.get(k.robot)  # revived: a new pid
            k.t, k.tasks = now, w.commitments(k.robot)
            k.pid = info.pid if info else 0
            k.wall = time.time()
            if info is not None:
                signal_group(info.pgid, signal.SIGKILL)
            for fault in crash_faults(k.robot, w.world_state):  # its body stops too
                bus.publish(fault, sim_time=now)
            w.observer.killed(now, k.robot)
            if progress is not None:
                progress.killed(k.robot)
            # The fault goes into the monitor's log (it cannot know a death was injected).
            append_event(self.rd.events, event(now, "robot_killed", robot=k.robot,
                                               wall=round(k.wall, 6)))
            child = children.get(k.robot)
            if child is not None:
                child.popen.poll()
            self.say(f"killed {k.robot} (pid {k.pid}) at t={now:.2f}"
                     + (f", was on {', '.join(sorted(k.tasks))}" if k.tasks else ""))

    def observe(self, w: RunWatch) -> None:
        """Note when each applied kill was seen (token lost) and its task given to others."""
        for k in self.records:
            if not k.done:
                continue
            if k.detected_wall is None:
                later = [x for x in w.losses.get(k.robot, []) if x >= k.wall]
                if later:
                    k.detected_wall = later[0]
                    self.say(f"{k.robot} seen dead after {(later[0] - k.wall) * 1e3:.1f} ms")
            if k.reassigned_wall is None and k.tasks:
                for aw in w.awards:
                    if aw.wall >= k.wall and aw.task in k.tasks and k.robot not in aw.members:
                        k.reassigned_wall, k.reassigned_task = aw.wall, aw.task
                        self.say(f"{aw.task} reassigned to {', '.join(aw.members)} "
                                 f"{(aw.wall - k.wall) * 1e3:.0f} ms after the kill")
                        break

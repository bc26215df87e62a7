"""`muster up`: launch and supervise a whole run on this machine (docs/architecture.md §1, §8).

Every part is its own OS process, started with subprocess in its own process group: the router
(`muster router` on a free 127.0.0.1 port, unless --router), the monitor, one `muster agent`
per robot and the world. The launcher is a Zenoh client too (node "launcher", muster.watch): it
waits for readiness through liveliness, applies `--kill ROBOT@SECONDS` at world (sim) times with
SIGKILL to the robot's process group, detects completion from the world's task events (and its
snapshot), and stops everything by process group on completion, timeout or Ctrl-C.

Start order, and why: the router first (its ROUTER_READY line gives the endpoint); then the
monitor (its token), so it sees the run from the start; then the agents, whose tokens say they
are subscribed and wait for the world's clock; the world last (its token), so every robot's
core starts at about sim time 0 with its team already known, as in `muster sim`.
"""

from __future__ import annotations

import json
import logging
import shutil
import signal
import time
from dataclasses import KW_ONLY, dataclass, replace
from pathlib import Path

from missions.dump import dumps_mission
from missions.model import Mission
from monitor.events import read_events
from protocol.bus import BusError
from protocol.keys import MONITOR_NODE
from protocol.zenoh_bus import ZenohBus

from .children import Child, NotReady, endpoint_free, free_endpoint, muster_argv, spawn, stop_groups
from .errors import EXIT_NOT_ACHIEVED, EXIT_OK, UsageError
from .inputs import check_strategy, load_any, parse_kills
from .planned_schedule import DEFAULT_SOLVE_SECONDS, PlanWatch, needed, with_schedule
from .progress import make_progress
from .resources import UsageLog
from .run_summary import KillRecord, run_summary
from .run_kills import KillSchedule
from .rundir import RunDir, RunTable
from .disrupt import Disruptions
from .faultplan import parse_faults
from .secure_run import SecureRun
from .stall import run_stall_bound
from .strategy_cli import argv as strategy_argv
from .strategy_cli import check_mission
from .timeouts import DEFAULT_TIMEOUT
from .watch import RunWatch
from .zenoh_access import ZenohAccess, base_config

log = logging.getLogger("muster.up")

LAUNCHER_NODE = "launcher"
STOP_GRACE = 5.0  # wall s a process gets to exit after SIGTERM before SIGKILL
WORLD_CHECK_EVERY = 2.0  # wall s between looks at the world's snapshot
USAGE_EVERY = 5.0  # wall s between readings of the processes' memory and CPU


@dataclass(frozen=True)
class UpRequest:
    mission: str
    _: KW_ONLY  # options by name only: a dozen in a row, by position, are easily misread
    robots: int | None = None
    strategy: str = "dptss"
    strategy_options: object = None  # its options object (muster.strategy_cli.resolve)
    speed: float = 1.0
    seed: int = 0
    headless: bool = False
    json_file: str | None = None
    run_dir: str | None = None
    kills: tuple[str, ...] = ()
    timeout: float | None = DEFAULT_TIMEOUT  # wall seconds for the whole run (None: never)
    router: str | None = None
    ready_timeout: float = 60.0  # wall seconds for every process to come up
    journal: bool = False  # every agent journals its core's events to logs/<id>.journal
    stall_timeout: float | None = None  # sim s without task progress: stalled (None: derived)
    faults: tuple[str, ...] = ()  # --fault specs (muster.faultplan)
    listen: str | None = None  # the run's router also listens here, for outside tools
    agent_nice: int = 5  # agents' CPU priority below the router's, world's and monitor's
    secure: bool = False  # per-process credentials and the mission's ACL (muster.secure_run)
    solve_seconds: float = DEFAULT_SOLVE_SECONDS  # planned without a schedule: solve first


@dataclass
class UpOutcome:
    achieved: bool
    reason: str
    summary: dict
    run_dir: Path
    stop_signal: int | None = None  # the signal (Ctrl-C: SIGINT) that stopped the run

    @property
    def exit_code(self) -> int:
        """0 achieved; 128 + N stopped by signal N (130 for Ctrl-C, as a shell reports it: a
        stop asked for is no failed mission); 1 not achieved."""
        if self.achieved:
            return EXIT_OK
        return 128 + self.stop_signal if self.stop_signal else EXIT_NOT_ACHIEVED


class Launcher:
    """One run of `muster up`; `run()` returns its outcome (UsageError for bad input)."""

    def __init__(self, req: UpRequest, out=None) -> None:
        self.req = req
        self.mission: Mission = self._load()
        self.kills = [KillRecord(r, t) for r, t in
                      sorted(parse_kills(list(req.kills), self.mission), key=lambda k: k[1])]
        self.stall_bound = run_stall_bound(self.mission) if req.stall_timeout is None \
            else req.stall_timeout
        self.fault_specs = parse_faults(list(req.faults), self.mission)
        if not 0 <= req.agent_nice <= 19:
            raise UsageError(f"--agent-nice must be within 0..19, got {req.agent_nice}")
        self.disrupt: Disruptions | None = None
        self.rd = RunDir.create(self.mission.id, req.run_dir)
        self.secure = SecureRun(self.rd.path, self.mission.id,
                                [r.id for r in self.mission.robots]) if req.secure else None
        self.kill_schedule = KillSchedule(self.kills, self.rd, self._say)
        self.children: dict[str, Child] = {}
        self.table: RunTable | None = None
        self.bus: ZenohBus | None = None
        self.watch: RunWatch | None = None
        self.progress = None
        self.interrupted = False
        self.stop_signal: int | None = None
        self.t_launch = time.monotonic()
        self.wall_start = 0.0  # monotonic, when the world came up
        self.wall_end = 0.0
        self.started_wall: float | None = None  # unix s, when the world came up
        self.usage = UsageLog()
        self._out = out
        self.plan_watch = self._planned_schedule()

    def _planned_schedule(self) -> PlanWatch | None:
        """planned: its schedule (solved into the run directory when none was given, every
        agent handed the file) and the watch that ends the run once the plan broke."""
        req = self.req
        if req.strategy != "planned":
            return None
        options = with_schedule(req.strategy, req.strategy_options, self.mission,
                                self.rd.path / "schedule.json", req.solve_seconds,
                                say=self._say, where=req.mission)
        if options is not req.strategy_options:
            self.req = replace(req, strategy_options=options)
            check_mission(req.strategy, options, self.mission)
        return PlanWatch(options.schedule, self.mission)

    # ------------------------------------------------------------------ input

    def _load(self) -> Mission:
        req = self.req
        check_strategy(req.strategy)
        if not req.speed > 0:
            raise UsageError(f"--speed must be > 0, got {req.speed}")
        if req.timeout is not None and not req.timeout > 0:
            raise UsageError(f"--timeout must be > 0 seconds (0: never), got {req.timeout}")
        if req.stall_timeout is not None and req.stall_timeout < 0:
            raise UsageError(f"--stall-timeout must be >= 0 sim seconds (0: never), got "
                             f"{req.stall_timeout}")
        if req.router is not None and req.listen is not None:
            raise UsageError("--listen sets where the run's own router listens; with --router "
                             "there is none (make that router listen there instead)")
        for option, endpoint in (("--router", req.router), ("--listen", req.listen)):
            if endpoint is not None:
                from protocol.zenoh_config import EndpointError, check_endpoint
                try:
                    check_endpoint(endpoint)
                except EndpointError as exc:
                    raise UsageError(f"{option}: {exc}") from None
        if req.secure and req.router is not None:
            raise UsageError("--secure starts its own router with the mission's ACL: not with "
                             "--router")
        mission = load_any(req.mission, req.robots)
        if not needed(req.strategy, req.strategy_options):  # (else: once it is solved)
            check_mission(req.strategy, req.strategy_options, mission)
        return mission

    def _write_mission(self) -> None:
        src = Path(self.req.mission)
        if self.req.robots is None and src.suffix == ".toml":
            shutil.copyfile(src, self.rd.mission)
        else:
            self.rd.mission.write_text(dumps_mission(
                self.mission, comment=f"{src.name} as run by muster up"), encoding="utf-8")

    # ------------------------------------------------------------------ run

    def run(self) -> UpOutcome:
        self._write_mission()
        handlers = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        reason = "interrupted"
        try:
            try:
                self._bring_up()
                if not self.interrupted:
                    reason = self._supervise()
            except NotReady as exc:
                reason = f"not ready: {exc}"
                self._say(f"error: {exc}")
        finally:
            self.wall_end = self.wall_end or time.monotonic()
            self._sample_usage()  # their CPU to the end, before they are stopped
            self._stop_everything()
            for s, h in handlers.items():
                signal.signal(s, h)
        return self._finish(reason)

    def _on_signal(self, signum: int, *_: object) -> None:
        self.interrupted = True
        self.stop_signal = self.stop_signal or signum

    def _say(self, line: str) -> None:
        if self.progress is not None:
            self.progress.note(line)
        elif self._out is not None:
            self._out(f"[up] {line}")
        else:
            print(f"[up] {line}", flush=True)

    # ------------------------------------------------------------------ bring-up

    def _deadline(self) -> float:
        return time.monotonic() + self.req.ready_timeout

    def _bring_up(self) -> None:
        endpoint = self.req.router or self._start_router()
        self.table = RunTable(self.mission.id, endpoint, launcher_pid=_pid(), started=time.time(),
                              external_router=self.req.router is not None)
        self._record()
        try:
            self.bus = ZenohBus(LAUNCHER_NODE, self.mission.id, endpoint,
                                base=base_config(self._access(LAUNCHER_NODE)))
        except BusError as exc:
            raise UsageError(str(exc)) from None
        self.watch = RunWatch(self.bus, self.mission)
        self.watch.setup()
        mission_file = str(self.rd.mission)
        self._spawn(MONITOR_NODE, "monitor", muster_argv(
            "monitor", "--mission", mission_file, "--connect", endpoint,
            "--run-dir", str(self.rd.path), "--strategy", self.req.strategy,
            "--seed", str(self.req.seed), *self._access(MONITOR_NODE).argv()))
        self._wait_tokens([MONITOR_NODE])
        for r in self.mission.robots:
            self._spawn(r.id, "agent", muster_argv(
                "agent", "--id", r.id, "--mission", mission_file, "--connect", endpoint,
                *strategy_argv(self.req.strategy, self.req.strategy_options),
                "--seed", str(self.req.seed), "--log", str(self.rd.log(r.id)), "-v",
                "--nice", str(self.req.agent_nice), *self._access(r.id).argv(),
                *(("--journal", str(self.rd.journal(r.id))) if self.req.journal else ())))
        self._wait_tokens([r.id for r in self.mission.robots])
        if self.interrupted:
            return
        self._spawn("world", "world", muster_argv(
            "world", mission_file, "--connect", endpoint, "--speed", f"{self.req.speed:g}",
            "--seed", str(self.req.seed), *self._access("world").argv()))
        self._wait_tokens(["world"])
        self.wall_start = time.monotonic()
        self.started_wall = time.time()
        self.disrupt = Disruptions(self.fault_specs, self.req.speed, self.mission.id, endpoint,
                                   spawn=lambda n, r, argv: self._spawn(n, r, argv),
                                   proc=self._proc, access=self._access)
        self._say(f"{len(self.mission.robots)} robots up, world at x{self.req.speed:g}; "
                  f"run directory {self.rd.path}")

    def _start_router(self) -> str:
        for attempt in range(3):
            endpoint = free_endpoint()
            also = ("--listen", self.req.listen) if self.req.listen else ()
            if self.secure is not None:
                also += self.secure.router_argv()
            child = self._spawn("router", "router", muster_argv("router", "--listen", endpoint,
                                                                *also), record=False)
            try:
                match = child.wait_line(r"^ROUTER_READY (\S+)", self.req.ready_timeout,
                                        abort=lambda: self.interrupted)
            except NotReady as exc:
                if self.req.listen and "address already in use" in str(exc) \
                        and not endpoint_free(self.req.listen):
                    raise UsageError(f"--listen {self.req.listen}: address already in use "
                                     "(another router or run there?)") from None
                if attempt < 2 and "address already in use" in str(exc):
                    continue  # the free port was taken meanwhile: another one
                raise
            if match is None:
                raise NotReady("interrupted while the router started")
            return match.group(1)
        raise AssertionError("unreachable")

    def _access(self, node: str) -> ZenohAccess:
        """How `node` connects: as itself in a secured run, plainly otherwise."""
        return self.secure.access(node) if self.secure is not None else ZenohAccess()

    def _spawn(self, name: str, role: str, argv: tuple[str, ...], record: bool = True) -> Child:
        try:
            child = spawn(name, role, argv, self.rd.log(name))
        except OSError as exc:
            raise NotReady(f"cannot start {name}: {exc}") from None
        self.children[name] = child
        if record:
            self._record()
        return child

    def _record(self) -> None:
        """pids.json with every process started so far (before any can have been revived)."""
        assert self.table is not None
        for name, child in self.children.items():
            self.table.processes[name] = child.info()
        self.rd.write_table(self.table)

    def _wait_tokens(self, nodes: list[str]) -> None:
        """Poll the bus until every node's liveliness token is seen (bounded)."""
        assert self.watch is not None and self.bus is not None
        deadline = self._deadline()
        while not self.interrupted:
            missing = [n for n in nodes if n not in self.watch.alive]
            if not missing:
                return
            for n in missing:
                child = self.children.get(n)
                if child is not None and child.popen.poll() is not None:
                    raise NotReady(f"{n} exited (code {child.popen.returncode}) before it came "
                                   f"up{_tail(child)}")
            if time.monotonic() > deadline:
                raise NotReady(f"not up within {self.req.ready_timeout:g} s: "
                               f"{', '.join(missing)} (logs in {self.rd.path / 'logs'})")
            self.bus.poll(timeout=0.1)

    # ------------------------------------------------------------------ supervision

    def _supervise(self) -> str:
        w = self.watch
        assert w is not None and self.bus is not None
        self.progress = make_progress(w, self.mission, self.req.headless, self.rd)
        self._next_check = time.monotonic() + WORLD_CHECK_EVERY
        self._next_usage = time.monotonic()
        try:
            if self.progress.drives:  # the live view's event loop calls the step
                # (leaving the view is Ctrl-C: the run stops, exit 130)
                return self.progress.run(self._supervise_step,
                                         lambda: self._on_signal(signal.SIGINT))
            self.progress.start()
            while (reason := self._supervise_step(0.05)) is None:
                pass
            return reason
        finally:
            self.progress.stop()
            self.progress = None

    def _supervise_step(self, wait: float = 0.0) -> str | None:
        """One turn of supervision: take in the traffic (waiting up to `wait` s for it), apply
        kills and faults, and say how the run ended once it did (None while it goes on)."""
        w = self.watch
        assert w is not None and self.bus is not None and self.progress is not None
        self.bus.poll(timeout=wait)
        if time.monotonic() >= self._next_usage:
            self._next_usage = time.monotonic() + USAGE_EVERY
            self._sample_usage()
        self.kill_schedule.apply_due(w, self.bus, self.progress, self.children)
        self.kill_schedule.observe(w)
        if self.disrupt is not None and self.disrupt.specs:
            for line in self.disrupt.step(w.now(), w.alive, w.losses,
                                          self.bus.router_connected()):
                self._say(line)
        if w.complete:
            self.wall_end = time.monotonic()
            self.progress.update()
            self._await_monitor_end()
            return "achieved"
        if self.interrupted:
            return "interrupted"
        if self.req.timeout is not None and \
                time.monotonic() - self.t_launch > self.req.timeout:
            return f"timeout after {self.req.timeout:g} s (--timeout)"
        if self.plan_watch is not None and (why := self.plan_watch.broken(w)):
            self.wall_end = time.monotonic()
            return f"not achievable as planned: {why}"
        if self.stall_bound > 0 and w.stalled_for() > self.stall_bound:
            self.wall_end = time.monotonic()
            return (f"stalled: no task started, advanced or achieved for "
                    f"{w.stalled_for():.0f} sim s (bound {self.stall_bound:.0f} s); "
                    f"{w.stuck()}")
        world = self.children.get("world")
        if world is not None and world.popen.poll() is not None:
            return f"the world exited (code {world.popen.returncode}){_tail(world)}"
        if time.monotonic() >= self._next_check:
            self._next_check = time.monotonic() + WORLD_CHECK_EVERY
            w.check_world()
        self.progress.update()
        return None

    def _await_monitor_end(self, timeout: float = 5.0) -> None:
        """Give a live monitor the time to hear the last task events and write its run_end
        (it writes it itself once it counts every task achieved), so its log ends complete;
        bounded, and skipped when no monitor runs."""
        assert self.bus is not None
        if MONITOR_NODE not in (self.watch.alive if self.watch else set()):
            return
        deadline = time.monotonic() + timeout
        offset = 0
        while time.monotonic() < deadline:
            try:
                with open(self.rd.events, "rb") as fh:
                    fh.seek(offset)
                    chunk = fh.read()
            except FileNotFoundError:
                chunk = b""
            cut = chunk.rfind(b"\n") + 1
            if any(_is_run_end(line) for line in chunk[:cut].splitlines()):
                return
            offset += cut
            self.bus.poll(timeout=0.1)

    def _proc(self, name: str):
        """The current process entry of `name` (a revived one from pids.json)."""
        child = self.children.get(name)
        try:
            table = self.rd.read_table()
        except UsageError:
            table = None
        entry = table.processes.get(name) if table else None
        if child is not None and (entry is None or entry.started <= child.started):
            return child.info()
        return entry

    def _sample_usage(self) -> None:
        """PSS and CPU of every process of the run (revived ones from pids.json)."""
        table = self._current_table()
        for p in (table.processes.values() if table else ()):
            self.usage.sample(p.name, p.role, p.pid)

    # ------------------------------------------------------------------ stop and summary

    def _stop_everything(self) -> None:
        """Monitor first (its log ends clean), then agents and world, the router last."""
        table = self._current_table()
        procs = list(table.processes.values()) if table else []
        ours = list(self.children.values())
        stop_groups([p for p in procs if p.role == "monitor"], STOP_GRACE, ours)
        stop_groups([p for p in procs if p.role in ("agent", "world", "rogue")], STOP_GRACE,
                    ours)
        if self.bus is not None:
            self.bus.close()
        routers = [p for p in procs if p.role == "router"]
        if "router" in self.children and not routers:
            routers = [self.children["router"].info()]
        stop_groups(routers, STOP_GRACE, ours)

    def _current_table(self) -> RunTable | None:
        if self.table is None:
            if "router" in self.children:  # died before pids.json: stop what we started
                return RunTable(self.mission.id, "", _pid(), time.time(),
                                {n: c.info() for n, c in self.children.items()})
            return None
        try:
            table = self.rd.read_table()  # revived processes are in it
        except UsageError:
            table = self.table
        for name, child in self.children.items():  # and whatever we started ourselves
            if name not in table.processes:
                table.processes[name] = child.info()
        return table

    def _finish(self, reason: str) -> UpOutcome:
        w = self.watch
        events = read_events(self.rd.events) if self.rd.events.exists() else []
        if not events and w is not None:
            events = w.observer.log.events  # no monitor log: what the launcher heard
        table = self._current_table()
        achieved = dict(w.achieved) if w else {}
        wall = (self.wall_end - self.wall_start) if self.wall_start else 0.0
        summary = run_summary(events, self.mission, strategy=self.req.strategy,
                              seed=self.req.seed, achieved=achieved, wall_seconds=wall,
                              messages=w.observer.messages if w else {}, kills=self.kills,
                              processes=list(table.processes.values()) if table else [],
                              started=w.started if w else None)
        summary["reason"] = reason
        summary["stall_bound"] = self.stall_bound  # (sim s; the report shades stalls by it)
        summary["run_dir"] = str(self.rd.path)
        summary["resources"] = self.usage.to_json()
        summary["faults"] = self.disrupt.to_json() if self.disrupt is not None else []
        summary["started_wall"] = self.started_wall
        text = json.dumps(summary, indent=2) + "\n"
        self.rd.summary.write_text(text, encoding="utf-8")
        if self.req.json_file:
            Path(self.req.json_file).parent.mkdir(parents=True, exist_ok=True)
            Path(self.req.json_file).write_text(text, encoding="utf-8")
        return UpOutcome(bool(summary["achieved"]), reason, summary, self.rd.path,
                         self.stop_signal)


def _is_run_end(line: bytes) -> bool:
    try:
        rec = json.loads(line)
    except ValueError:
        return False
    return isinstance(rec, dict) and rec.get("kind") == "run_end"


def _pid() -> int:
    import os
    return os.getpid()


def _tail(child: Child) -> str:
    lines = child.tail()
    return (f"; log {child.log}:\n  " + "\n  ".join(lines)) if lines else f"; log {child.log}"

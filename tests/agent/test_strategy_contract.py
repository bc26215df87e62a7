"""The strategy contract (as the bus contract suite is for buses): every registered strategy,
the toy of docs/core.md among them, runs small missions in `muster sim` and must achieve them,
start no task before its dependencies are achieved, give every member a role it can fill, keep
the run's invariants, and give the same run for the same seed."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from agent import strategies
from agent.core import DecisionCore
from agent.events import Start, Tick
from agent.strategy import CoreConfig
from missions.generate import random_mission
from missions.loader import load_mission
from missions.psplib import parse_sm, suite_dir, to_mission
from monitor.invariants import check
from muster.planned_schedule import with_schedule
from muster.sim.engine import SimOptions, Simulation, simulate
from protocol.messages import Award
from tests.agent import polite_strategy, toy_strategy  # noqa: F401 (register "polite", "first")
from tests.agent.agent_kit import QUIET, bodies, dwell_mission, task
from tests.monitor.statekit import ROOT

FAST = CoreConfig(status_period=0.0, status_on_change=False)
MISSIONS = {
    "smoke": lambda: load_mission(ROOT / "missions/smoke.toml"),
    "heavy-boxes": lambda: load_mission(ROOT / "missions/heavy-boxes.toml"),
    "random-8x5": lambda: random_mission(8, 5, seed=4),
    "j301_1": lambda: to_mission(parse_sm(suite_dir("j30") / "j301_1.sm")),
}


# `planned` needs muster solve's schedule of the mission: solved once per mission (as muster
# sim does when given none), so it runs the same missions by the same checks as the others.
_SCHEDULES = tempfile.TemporaryDirectory(prefix="muster-contract-")
_solved: dict[str, object] = {}


def options_for(strategy: str, mission_name: str, mission, options: object) -> object:
    if strategy != "planned" or options is not None:
        return options
    if mission_name not in _solved:
        dest = Path(_SCHEDULES.name) / f"{mission_name}.json"
        _solved[mission_name] = with_schedule("planned", None, mission, dest, 20.0)
    return _solved[mission_name]


def run(strategy: str, mission_name: str, seed: int = 1, options: object = None):
    mission = MISSIONS[mission_name]()
    options = options_for(strategy, mission_name, mission, options)
    return mission, simulate(mission, SimOptions(strategy=strategy, strategy_options=options,
                                                 seed=seed, config=FAST, max_time=5000.0))


@pytest.mark.parametrize("mission_name", list(MISSIONS))
@pytest.mark.parametrize("strategy", strategies.names())
def test_every_strategy_achieves_small_missions_by_the_rules(strategy, mission_name):
    mission, r = run(strategy, mission_name)
    assert r.achieved, (strategy, mission_name, r.makespan)
    assert check(r.events, mission) == []
    tasks = mission.task_by_id
    done: dict[str, float] = {}
    for e in r.events:
        if e["kind"] == "task_achieved":
            done.setdefault(e["task"], e["t"])
        elif e["kind"] == "task_started":
            missing = [d for d in tasks[e["task"]].deps if d not in done]
            assert not missing, f"{e['task']} started at {e['t']} before {missing}"
        elif e["kind"] == "award":
            task = tasks[e["task"]]
            for robot, role in e["roles"].items():
                assert mission.robot_type(robot).has_all(task.roles[role].caps), (e, robot)


@pytest.mark.parametrize("strategy", strategies.names())
def test_every_strategy_is_deterministic_for_a_seed(strategy):
    runs = [run(strategy, "random-8x5", seed=7)[1] for _ in range(2)]
    strip = [[{k: v for k, v in e.items() if k != "wall"} for e in r.events] for r in runs]
    assert strip[0] == strip[1] and runs[0].makespan == runs[1].makespan


def test_a_strategy_draws_from_its_own_seeded_random_source():
    """The toy's pick=random draws from the view's source: seeded from the run's seed and the
    robot's id, the same for a seed, and another for another seed."""
    opts = toy_strategy.FirstOptions(pick="random")
    first = run("first", "random-8x5", 1, opts)[1]
    again = run("first", "random-8x5", 1, opts)[1]
    other = run("first", "random-8x5", 2, opts)[1]
    order = [[e["task"] for e in r.events if e["kind"] == "award"] for r in (first, again, other)]
    assert order[0] == order[1] and order[0] != order[2]
    assert first.achieved and other.achieved


def test_options_reach_every_core_and_unknown_ones_are_refused():
    spec, opts = strategies.resolve("dptss", ["initial_passes=7", "plan_tolerance=0.5"])
    assert (opts.initial_passes, opts.plan_tolerance) == (7, 0.5)
    assert strategies.to_pairs(spec, opts) == ["initial_passes=7", "plan_tolerance=0.5"]
    with pytest.raises(strategies.OptionError, match="no option 'nope'"):
        strategies.resolve("dptss", ["nope=1"])
    with pytest.raises(strategies.OptionError, match="expected int"):
        strategies.resolve("dptss", ["initial_passes=many"])
    with pytest.raises(ValueError, match="unknown strategy 'nope'; known: dptss, greedy"):
        strategies.get("nope")
    from muster.sim.engine import Simulation

    sim = Simulation(MISSIONS["smoke"](), SimOptions(strategy="dptss", strategy_options=opts))
    assert {c.strategy.options.initial_passes for c in sim.cores.values()} == {7}


def test_an_option_file_is_read_and_pairs_override_it(tmp_path):
    f = tmp_path / "opts.toml"
    f.write_text("[dptss]\ninitial_passes = 50\nrepair_passes = 3\n[greedy]\n")
    _, opts = strategies.resolve("dptss", ["repair_passes=2"], f)
    assert (opts.initial_passes, opts.repair_passes) == (50, 2)
    f.write_text("[dptss]\ninitial_passes = 'many'\n")
    with pytest.raises(strategies.OptionError, match="expected int"):
        strategies.resolve("dptss", [], f)


@pytest.mark.parametrize("mission_name", ["random-8x5", "heavy-boxes", "j301_1"])
def test_a_strategy_gives_up_a_task_and_talks_through_its_own_messages(mission_name):
    """The toy "polite": every robot acquiesces its first executing task once (leave reason
    "acquiesced", no penalty), which the team takes up again, and says so by an `ext`
    message that every other robot running it hears, decoded, in its `on_message`."""
    mission = MISSIONS[mission_name]()
    sim = Simulation(mission, SimOptions(strategy="polite", seed=1, config=FAST,
                                         max_time=5000.0))
    r = sim.run()
    assert r.achieved and check(r.events, mission) == []
    gave_up = [e for e in r.events if e["kind"] == "leave" and e["reason"] == "acquiesced"]
    yielded = {c.me: c.strategy.yielded for c in sim.cores.values() if c.strategy.yielded}
    assert yielded and {(e["robot"], e["task"]) for e in gave_up} == set(yielded.items())
    for core in sim.cores.values():
        said = {(s, "yielded", t) for s, t in yielded.items() if s != core.me}
        heard = {(s, k, t) for s, k, t, _ in core.strategy.heard}
        assert heard == said, core.me
        assert all(d["task"] == t and isinstance(d["at"], float)
                   for _, _, t, d in core.strategy.heard)
        assert core.rejected_extensions == 0
    assert all(not core.b.tasks[t].penalized for core in sim.cores.values()
               for t in yielded.values())


def test_a_core_drops_another_strategys_messages_and_a_body_that_does_not_unpack():
    from agent.core import DecisionCore
    from agent.events import PeerMessage, Start
    from protocol.extension import pack
    from protocol.messages import Extension

    mission = MISSIONS["random-8x5"]()
    core = DecisionCore(mission, "r1", "polite")
    core.handle(Start(0.0))
    feed = [Extension(strategy="polite", kind="k", body=pack((1, "a"))),
            Extension(strategy="cbba", kind="k", body=pack(2)),
            Extension(strategy="polite", kind="k", body=b"\xc1")]
    for body in feed:
        core.handle(PeerMessage(1.0, "r2", body))
    assert core.strategy.heard == [("r2", "k", "", (1, "a"))]
    assert core.rejected_extensions == 1
    out = core.handle(PeerMessage(1.0, "r2", feed[0]))
    assert not [a for a in out if isinstance(getattr(a, "body", None), Extension)]


# planned does not: a failed task stays undone by design (execution monitoring, no
# re-planning; tests/agent/test_planned_strategy.py holds it to that instead).
@pytest.mark.parametrize("strategy", [n for n in strategies.names() if n != "planned"])
def test_a_robot_penalised_for_a_task_nobody_else_can_do_takes_it_again(strategy):
    """The failure penalty puts the others first; it must not leave a task nobody else can do
    undone for ever (a stall the watchdog gave up on, and the robot is the last able one)."""
    m = dwell_mission(task("t1", "x", 1, 2), fleet="a = 1")
    core = DecisionCore(m, "r1", strategy, QUIET)
    core.b.penalize("t1", ["r1"])
    out = core.handle(Start(0.0))
    for t in range(1, 30):
        out += core.handle(Tick(float(t)))
    awards = [a.task for a in bodies(out, Award)]  # (polite gives its first task up once)
    assert awards and set(awards) == {"t1"}

"""What the world sends each agent: its own body (world/body/<id>) and the moved objects."""

from __future__ import annotations

from protocol.messages import ObjectState, RobotState, WorldState
from world.telemetry import (BODY_PERIOD, OBJECT_MOVED, OBJECTS_PERIOD, POSE_PERIOD,
                             AgentTelemetry)


def robot(rid: str, x: float = 1.0, speed: float = 0.0, task: str = "") -> RobotState:
    return RobotState(id=rid, x=x, y=2.0, theta=0.0, battery=100.0, speed=speed, task=task)


def sample(t: float, *robots: RobotState, objects: tuple = ()) -> WorldState:
    return WorldState(time=t, robots=robots, objects=objects, speed=5.0)


def test_every_body_first_then_changed_ones_soon_and_the_rest_every_pose_period() -> None:
    tel = AgentTelemetry()
    first = tel.bodies(sample(0.0, robot("r1"), robot("r2")))
    assert [b.robot.id for b in first] == ["r1", "r2"] and first[0].speed == 5.0
    # r1 starts driving (a change: soon) and drives on, r2 rests: both every POSE_PERIOD then
    t, sent, x = 0.0, {"r1": [], "r2": []}, 1.0
    while t < 2 * POSE_PERIOD - 1e-9:
        t = round(t + 0.05, 6)
        x += 0.05
        for b in tel.bodies(sample(t, robot("r1", x=x, speed=0.5), robot("r2"))):
            sent[b.robot.id].append(b.time)
    assert sent["r1"] == [BODY_PERIOD, BODY_PERIOD + POSE_PERIOD]
    assert sent["r2"] == [POSE_PERIOD, 2 * POSE_PERIOD]
    # it stops: the agent hears the arrival within BODY_PERIOD, not POSE_PERIOD
    stop = [b.time for b in tel.bodies(sample(round(t + BODY_PERIOD, 6), robot("r1", x=x)))]
    assert stop == [round(t + BODY_PERIOD, 6)]


def test_a_change_of_task_or_stop_counts_as_a_change() -> None:
    tel = AgentTelemetry()
    tel.bodies(sample(0.0, robot("r1")))
    assert tel.bodies(sample(BODY_PERIOD / 2, robot("r1", task="t1"))) == []
    assert [b.robot.task for b in tel.bodies(sample(BODY_PERIOD, robot("r1", task="t1")))] \
        == ["t1"]


def test_objects_are_sent_when_they_moved_at_a_bounded_rate_or_changed_holder_at_once() -> None:
    tel = AgentTelemetry()
    box, can = ObjectState(id="box1", x=4.0, y=6.0), ObjectState(id="can1", x=7.0, y=3.0)
    assert tel.objects(sample(0.0, objects=(box, can))) is None  # where the mission put them
    nudged = ObjectState(id="box1", x=4.0 + OBJECT_MOVED / 2, y=6.0)
    assert tel.objects(sample(1.0, objects=(nudged, can))) is None
    pushed = ObjectState(id="box1", x=4.0 + 2 * OBJECT_MOVED, y=6.0)
    held = ObjectState(id="can1", x=7.0, y=3.0, held_by="r2")
    moved = tel.objects(sample(2.0, objects=(pushed, held)))
    assert moved is not None and moved.objects == (pushed, held) and moved.time == 2.0
    further = ObjectState(id="box1", x=4.0 + 4 * OBJECT_MOVED, y=6.0)
    assert tel.objects(sample(2.0 + OBJECTS_PERIOD / 2, objects=(further, held))) is None
    dropped = ObjectState(id="can1", x=7.0, y=3.0)
    at_once = tel.objects(sample(2.0 + OBJECTS_PERIOD / 2, objects=(further, dropped)))
    assert at_once is not None and at_once.objects == (dropped,)  # (the box waits its turn)
    later = tel.objects(sample(2.0 + OBJECTS_PERIOD, objects=(further, dropped)))
    assert later is not None and later.objects == (further,)

"""PNG frames and trajectory plots."""

from __future__ import annotations

import struct

import pytest

from tests.world.builders import CAMERA, PUSHER, mission
from tests.world.scenario import all_types_mission, run_script
from world import WorldSim
from world.render import FrameWriter, render_frame, task_colour
from world.trajectories import PANEL_ROBOTS, build_trajectories, panels, plot_trajectories

PNG = b"\x89PNG\r\n\x1a\n"


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG
    return struct.unpack(">II", data[16:24])


def test_frames_and_trajectories_are_written(tmp_path):
    sim = WorldSim(all_types_mission(), seed=7)
    frames = FrameWriter(sim.mission, tmp_path / "frames")
    tracks: dict[str, list] = {}

    def tick(s: WorldSim) -> None:
        if s.steps % 120 == 0:
            for r in s.state().robots:
                tracks.setdefault(r.id, []).append((s.time, r.x, r.y))
        if s.steps % 2400 == 0:
            frames(s)

    run_script(sim, on_tick=tick)
    assert len(frames.written) >= 2
    w, h = png_size(frames.written[-1])
    assert w > 400 and h > 200
    final = render_frame(sim.mission, sim.state(), tmp_path / "final.png",
                         {b.task: b.state for b in sim.tasks.beliefs()})
    plot = plot_trajectories(sim.mission, tracks, tmp_path / "tracks.png")
    for p in (final, plot):
        assert png_size(p)[0] > 400
        assert p.stat().st_size > 10_000  # a real picture, not an empty canvas
    print(f"sample PNGs: {final} {plot}")


def test_task_colours_are_stable_and_distinct():
    m = all_types_mission()
    cols = [task_colour(t.id, m) for t in m.tasks]
    assert len(set(cols)) == len(cols)
    assert task_colour("push", m) == task_colour("push", m)
    assert task_colour("") != cols[0]


def gids(ax) -> set[str]:
    return {a.get_gid() for a in ax.get_children() if a.get_gid()}


def small_run():
    """all_types_mission: p1 and g1 drove, the box was pushed east, g1 carried the item; p2
    died at (3, 6) without a track."""
    m = all_types_mission()
    tracks = {"p1": [(0, 2.0, 5.0), (5, 8.0, 5.0), (9, 14.0, 5.2)],
              "g1": [(0, 2.0, 8.0), (4, 5.0, 8.0), (12, 15.5, 5.0)]}
    objects = {"box": [(6, 9.0, 5.5, 0.1), (10, 15.4, 5.6, 0.3)],
               "item": [(5, 5.1, 8.0, 0.0), (12, 15.5, 5.0, 0.0)]}
    return m, tracks, objects, [("p2", 3.0, 6.0)]


def test_trajectories_draw_zones_objects_and_death_spots():
    m, tracks, objects, deaths = small_run()
    fig = build_trajectories(m, tracks, objects, deaths)
    (ax,) = fig.axes
    assert {"zone:east", "zone:north", "obstacle", "box:box", "box-start:box", "item:item",
            "item-start:item", "death:p2", "track:p1", "track:g1"} <= gids(ax)
    by = {a.get_gid(): a for a in ax.get_children() if a.get_gid()}
    box = by["box:box"].get_corners().mean(axis=0)
    assert box == pytest.approx((15.4, 5.6))  # drawn where its last sample left it
    assert by["item:item"].center == pytest.approx((15.5, 5.0))
    assert by["item-start:item"].center == pytest.approx((5.0, 8.0))  # the mission's pose
    spot = by["death:p2"]
    assert (spot.get_xdata()[0], spot.get_ydata()[0]) == (3.0, 6.0)
    # without samples (a muster sim log) the objects are drawn where they started
    ax = build_trajectories(m, tracks).axes[0]
    by = {a.get_gid(): a for a in ax.get_children() if a.get_gid()}
    assert by["item:item"].center == pytest.approx((5.0, 8.0)) and "item-start:item" not in by


def test_trajectory_legend_lies_outside_the_arena():
    m, tracks, objects, deaths = small_run()
    fig = build_trajectories(m, tracks, objects, deaths)
    fig.canvas.draw()
    (ax,) = fig.axes
    leg, arena = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert leg.x0 >= arena.x1 and leg.x1 <= fig.bbox.x1  # right of the map, on the canvas
    assert {t.get_text() for t in ax.get_legend().get_texts()} >= {"p1", "g1", "died here"}


def big_fleet(pushers: int, cameras: int):
    robots = [(f"p{i}", PUSHER, (1.0 + i % 10, 1.0 + i // 10)) for i in range(1, pushers + 1)]
    robots += [(f"c{i}", CAMERA, (1.0 + i, 9.0)) for i in range(1, cameras + 1)]
    return mission(robots, mid="fleet")


def test_a_large_fleet_gets_one_small_map_per_robot_type():
    small = big_fleet(PANEL_ROBOTS - 2, 2)
    assert len(build_trajectories(small, {}).axes) == 1
    m = big_fleet(22, 8)  # 30 robots: pushers on two maps of 11, cameras on one
    groups = panels(m, [r.id for r in m.robots])
    assert [(t, len(ids)) for t, ids in groups] == [("pusher (p1–p11)", 11),
                                                    ("pusher (p12–p22)", 11),
                                                    ("camera (8 robots)", 8)]
    tracks = {r.id: [(0, *r.pose[:2]), (5, r.pose[0] + 2, r.pose[1] + 1)] for r in m.robots}
    fig = build_trajectories(m, tracks, deaths=[("p15", 5.0, 3.0)])
    assert [ax.get_title() for ax in fig.axes] == [t for t, _ in groups]
    assert "death:p15" in gids(fig.axes[1]) and "death:p15" not in gids(fig.axes[0])
    fig.canvas.draw()
    maps = [ax.get_window_extent() for ax in fig.axes]
    for ax, (_, ids) in zip(fig.axes, groups):
        leg = ax.get_legend()
        assert [t.get_text() for t in leg.get_texts()] == ids
        box = leg.get_window_extent()
        assert not any(box.overlaps(b) for b in maps)  # below its map, clear of the others
        assert box.y0 >= fig.bbox.y0


def test_trajectory_png_has_the_figure_size(tmp_path):
    m, tracks, objects, deaths = small_run()
    fig = build_trajectories(m, tracks, objects, deaths)
    want = tuple(int(round(v)) for v in fig.get_size_inches() * fig.dpi)
    p = plot_trajectories(m, tracks, tmp_path / "t.png", objects=objects, deaths=deaths)
    assert png_size(p) == want

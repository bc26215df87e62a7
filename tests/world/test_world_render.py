"""PNG frames and trajectory plots."""

from __future__ import annotations

import struct

from tests.world.scenario import all_types_mission, run_script
from world import WorldSim
from world.render import FrameWriter, plot_trajectories, render_frame, task_colour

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

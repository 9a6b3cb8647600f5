"""The renderer's two clocks. Each frame ended by glFinish has its own GL timer result when
render() returns. Pipelined frames (finish_frames = False) are never waited for: each
render() reports the newest frame whose query has completed, never a later one than itself,
and once the GL has finished every frame's time is there, each frame once and in order, so a
benchmark loses none. Pipelining changes the timing only, not the image."""

from __future__ import annotations

import numpy as np
import pytest


import prt.render
from render_reference import sun_lighting

FRAMES = 6


@pytest.fixture
def renderer(make_renderer, sample_bundle_path):
    renderer = make_renderer(64, 48)
    renderer.load_bundle(str(sample_bundle_path))
    renderer.set_lighting(sun_lighting(renderer.lighting_order).astype(np.float32))
    yield renderer
    renderer.finish_frames = True
    renderer.finish()
    renderer.take_gpu_frame_times()


def test_a_finished_frame_has_its_own_gl_time(renderer):
    renderer.finish_frames = True
    renderer.take_gpu_frame_times()
    for _ in range(3):
        renderer.render("raw")
        timings = renderer.timings
        assert timings["gpu_frame"] == timings["frame"] and timings["gpu_draw_us"] > 0
    taken = renderer.take_gpu_frame_times()
    assert [frame for frame, _ in taken] == [renderer.timings["frame"] - 2 + i for i in range(3)]


def test_pipelined_frames_report_each_gl_time_once_in_order(renderer):
    renderer.finish()
    renderer.take_gpu_frame_times()
    renderer.finish_frames = False
    first = renderer.timings["frame"] + 1
    for _ in range(FRAMES):
        renderer.render("raw")
        timings = renderer.timings
        # the newest completed frame: this one at the latest, earlier ones while the GL draws
        assert timings["gpu_frame"] <= timings["frame"]
    renderer.finish()
    taken = renderer.take_gpu_frame_times()
    assert [frame for frame, _ in taken] == list(range(first, first + FRAMES))
    assert all(microseconds >= 0 for _, microseconds in taken)  # llvmpipe's reads 0 for some
    assert renderer.timings["gpu_frame"] == first + FRAMES - 1
    assert renderer.take_gpu_frame_times() == []


def test_pipelining_leaves_the_image_as_it_was(renderer):
    renderer.finish_frames = True
    finished = renderer.render_image("raw")
    renderer.finish_frames = False
    pipelined = renderer.render_image("raw")
    assert np.array_equal(finished, pipelined)


def test_frame_ms_times_finished_frames_and_restores_pipelining(renderer):
    renderer.finish_frames = False
    medians = prt.render.frame_ms(renderer, ["raw", "unshadowed"], 2, clock="gpu")
    assert set(medians) == {"raw", "unshadowed"} and all(value > 0 for value in medians.values())
    assert renderer.finish_frames is False

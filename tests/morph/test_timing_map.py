"""morph.TimingMap: field sources, smoothing and ops, windows, easing, incrementality."""

from __future__ import annotations

import numpy as np
import pytest
from _morph_helpers import grid

import nodegraph_morph as ngm
from nodegraph_morph.fileformat import dumps, loads


def timing_graph(**params):
    v, f = grid(10, 10)
    g = ngm.Graph(settings={"frame_start": 1, "frame_end": 21, "fps": 24})
    mesh = g.add_node("morphtest.ArrayMesh", name="mesh", vertices=v, faces=f)
    tm = g.add_node("morph.TimingMap", name="tm", **params)
    g.connect(mesh, "mesh", tm, "mesh")
    return g, tm, v


def test_defaults_split_the_frame_range_between_field_zero_and_one():
    g, tm, _v = timing_graph(source="constant", value=0.0)
    t = g.evaluate(tm)
    assert np.all(t.start == 1.0) and np.all(t.end == 11.0)
    g.set_param(tm, "value", 1.0)
    t = g.evaluate(tm)
    assert np.all(t.start == 11.0) and np.all(t.end == 21.0)


def test_gradient_runs_along_the_axis_and_can_be_inverted():
    g, tm, v = timing_graph(source="gradient", axis=(1, 0, 0), spread=10.0, duration=5.0)
    t = g.evaluate(tm)
    assert np.allclose(t.start, 1.0 + 10.0 * v[:, 0])
    assert np.allclose(t.end - t.start, 5.0)
    g.set_param(tm, "invert", True)
    assert np.allclose(g.evaluate(tm).start, 1.0 + 10.0 * (1 - v[:, 0]))


@pytest.mark.parametrize("metric", ["euclidean", "geodesic"])
def test_falloff_from_a_vertex_set_is_zero_there_and_saturates_at_the_radius(metric):
    g, tm, v = timing_graph(source="falloff", falloff_vertices=[0], falloff_radius=0.5,
                            falloff_metric=metric, spread=10.0)
    start = g.evaluate(tm).start
    assert start[0] == 1.0
    far = np.linalg.norm(v - v[0], axis=1) > 0.75
    assert np.allclose(start[far], 11.0)
    assert np.all(np.diff(start[:10]) >= 0)  # grows along the first row


def test_smoothing_scale_offset_and_clamp_shape_the_field():
    painted = np.zeros(100)
    painted[55] = 1.0
    g, tm, _v = timing_graph(source="painted", painted=painted, spread=10.0)
    spike = g.evaluate(tm).start.copy()
    g.set_param(tm, "smooth_iterations", 3)
    smooth = g.evaluate(tm).start
    assert smooth[55] < spike[55] and np.count_nonzero(smooth > 1.0) > 1
    assert np.isclose(smooth.sum() - 100, spike.sum() - 100, rtol=0.2)
    g.set_params(tm, smooth_iterations=0, scale=3.0, offset=-0.5, clamp_min=0.0, clamp_max=1.0)
    t = g.evaluate(tm).start
    assert t[55] == 11.0 and t[0] == 1.0


def test_shift_moves_every_window_by_preset_increments():
    g, tm, _v = timing_graph()
    base = g.evaluate(tm).start.copy()
    g.set_params(tm, shift_steps=2, shift_increment="half-second")
    assert np.allclose(g.evaluate(tm).start, base + 24.0)
    g.set_params(tm, shift_steps=-1, shift_increment="tenth-of-range")
    assert np.allclose(g.evaluate(tm).start, base - 2.0)


def test_a_non_positive_duration_is_a_param_error():
    g, tm, _v = timing_graph()
    with pytest.raises(ngm.ParamError, match="duration"):
        g.set_param(tm, "duration", 0.0)


def test_easing_choices_reach_the_timing_value():
    g, tm, _v = timing_graph(easing="custom", easing_points=[[0, 0], [0.5, 0.8], [1, 1]])
    ease = g.evaluate(tm).easing
    assert np.isclose(ease(np.array([0.5]))[0], 0.8)
    g.set_param(tm, "easing_points", [[0, 0], [0.5, 0.8], [0.4, 1]])
    with pytest.raises(ngm.NodeComputeError, match="easing_points"):
        g.evaluate(tm)


def test_repainting_part_reports_only_the_repainted_vertices_even_with_smoothing():
    painted = np.zeros(100)
    g, tm, _v = timing_graph(source="painted", painted=painted, smooth_iterations=2)
    full = g.evaluate(tm)
    painted = painted.copy()
    painted[[44, 45]] = 0.7
    g.set_param(tm, "painted", painted)
    incremental = g.evaluate(tm)
    rows = g.last_stats.rows("tm")
    assert 2 < rows <= 2 + 2 * 12  # two vertices spread by two rings of the grid
    fresh = loads(dumps(g)).evaluate("tm")
    assert np.array_equal(incremental.start, fresh.start)
    assert np.array_equal(incremental.end, fresh.end)
    assert not np.array_equal(full.start, incremental.start)


def test_painting_the_duration_moves_ends_only_and_only_where_painted():
    g, tm, _v = timing_graph(source="gradient", axis=(1, 0, 0), spread=10.0, duration=4.0)
    before = g.evaluate(tm)
    exponent = np.zeros(100)
    exponent[[12, 13]] = [1.0, -1.0]            # twice as long, half as long
    g.set_param(tm, "painted_duration", exponent)
    after = g.evaluate(tm)
    assert g.last_stats.rows("tm") == 2
    assert np.array_equal(after.start, before.start)
    assert np.allclose((after.end - after.start)[[12, 13]], [8.0, 2.0])
    untouched = np.setdiff1d(np.arange(100), [12, 13])
    assert np.array_equal(after.end[untouched], before.end[untouched])
    fresh = loads(dumps(g)).evaluate("tm")      # and it saves: a fresh load agrees bitwise
    assert np.array_equal(after.end, fresh.end) and np.array_equal(after.start, fresh.start)


def test_a_duration_array_of_the_wrong_length_is_a_clear_error():
    g, tm, _v = timing_graph(source="constant", painted_duration=np.zeros(7))
    with pytest.raises(ngm.NodeComputeError, match="'painted_duration' has 7 values, the mesh"):
        g.evaluate(tm)

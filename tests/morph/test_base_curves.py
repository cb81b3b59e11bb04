"""morph.BaseCurves: one curve per chosen vertex, chord-relative storage, per-curve edits."""

from __future__ import annotations

import time

import numpy as np
import pytest
from _morph_helpers import bent, grid, morph_graph

import nodegraph_morph as ngm
from nodegraph_morph.geometry.chord import chord_frames, to_chord


def _curves(g, node="base"):
    return g.evaluate(node)


def test_new_intermediate_points_lie_evenly_on_the_straight_chord():
    g, n = morph_graph()
    g.set_param(n["base"], "intermediate", 3)
    block = _curves(g).blocks[0]
    p0, p1 = block.points[:, 0], block.points[:, -1]
    assert np.array_equal(p0, n["v"]) and np.array_equal(p1, bent(n["v"]))
    for k in (1, 2, 3):
        assert np.allclose(block.points[:, k], p0 + k / 4 * (p1 - p0), atol=1e-12)


def test_zero_intermediate_points_make_straight_two_point_curves():
    g, n = morph_graph()
    g.set_param(n["base"], "intermediate", 0)
    assert _curves(g).blocks[0].points.shape == (120, 2, 3)


@pytest.mark.parametrize("mode, param, value, expected", [
    ("indices", "indices", [7, 3, 3, 50], [3, 7, 50]),
    ("faces", "faces", [0], None),
])
def test_vertex_choice_by_index_list_or_faces(mode, param, value, expected):
    g, n = morph_graph()
    g.set_params(n["base"], vertices=mode, **{param: value})
    ids = _curves(g).blocks[0].vertex_ids
    if expected is None:
        expected = sorted(set(n["f"][0].tolist()))
    assert ids.tolist() == expected


def test_vertex_choice_by_selection_input():
    g, n = morph_graph()
    mask = np.zeros(120, bool)
    mask[[4, 9, 100]] = True
    sel = g.add_node("morphtest.Selection", mask=mask)
    g.connect(sel, "selection", n["base"], "selection")
    g.set_param(n["base"], "vertices", "selection")
    assert _curves(g).blocks[0].vertex_ids.tolist() == [4, 9, 100]


def test_mismatched_meshes_are_refused_naming_both_counts_or_the_face():
    g, n = morph_graph()
    v, f = grid(5, 5)
    g.set_params(n["dst"], vertices=v, faces=f)
    with pytest.raises(ngm.NodeComputeError, match="'source' has 120 vertices but 'target' has 25"):
        _curves(g)
    f2 = n["f"].copy()
    f2[3] = f2[3][::-1]
    g.set_params(n["dst"], vertices=bent(n["v"]), faces=f2)
    with pytest.raises(ngm.NodeComputeError, match="face 3"):
        _curves(g)


def test_edit_offsets_are_chord_frame_coordinates_scaled_by_the_chord():
    g, n = morph_graph()
    g.set_params(n["base"], edit_vertices=[65], edit_offsets=[[[0.0, 0.0, 0.2], [0, 0, 0]]])
    block = _curves(g).blocks[0]
    p0, p1 = block.points[65:66, 0], block.points[65:66, -1]
    frames, lengths = chord_frames(p0, p1, (1, 0, 0))
    local = to_chord(block.points[65:66, 1:-1], p0, p1, frames, lengths, [1 / 3, 2 / 3])
    assert np.allclose(local, [[[0, 0, 0.2], [0, 0, 0]]])


def test_one_edit_recomputes_and_reports_one_curve():
    g, n = morph_graph()
    _curves(g)
    g.set_params(n["base"], edit_vertices=[17], edit_offsets=[[[0, 0.1, 0], [0, 0.1, 0]]])
    _curves(g)
    assert g.last_stats.rows("base") == 1
    g.set_params(n["base"], edit_vertices=[17, 30],
                 edit_offsets=[[[0, 0.1, 0], [0, 0.1, 0]], [[0, 0, 0.3], [0, 0, 0]]])
    _curves(g)
    assert g.last_stats.rows("base") == 1  # only vertex 30 is new
    g.set_params(n["base"], edit_vertices=[30], edit_offsets=[[[0, 0, 0.3], [0, 0, 0]]])
    block = _curves(g).blocks[0]
    assert g.last_stats.rows("base") == 1  # vertex 17 back on its chord
    assert np.allclose(block.points[17, 1], block.points[17, 0]
                       + (block.points[17, -1] - block.points[17, 0]) / 3)


def test_swapping_the_target_keeps_each_curve_shape_in_its_chord_frame():
    g, n = morph_graph()
    offsets = [[[0.1, 0.2, 0.3], [0.0, -0.1, 0.2]]]
    g.set_params(n["base"], edit_vertices=[40], edit_offsets=offsets)
    _curves(g)
    moved = bent(n["v"])
    moved[36:48] = moved[36:48] * 1.5 + 0.2  # edit part of the target shape
    g.set_param(n["dst"], "vertices", moved)
    block = _curves(g).blocks[0]
    assert g.last_stats.rows("base") == 12  # only the curves of moved vertices
    p0, p1 = block.points[40:41, 0], block.points[40:41, -1]
    frames, lengths = chord_frames(p0, p1, (1, 0, 0))
    local = to_chord(block.points[40:41, 1:-1], p0, p1, frames, lengths, [1 / 3, 2 / 3])
    assert np.allclose(local, offsets)


def test_remap_sends_a_source_vertex_to_another_target_vertex():
    g, n = morph_graph()
    g.set_param(n["base"], "remap", [[3, 10]])
    block = _curves(g).blocks[0]
    assert np.array_equal(block.points[3, -1], bent(n["v"])[10])
    g.set_param(n["base"], "remap", [[3, 10], [4, 11]])
    _curves(g)
    assert g.last_stats.rows("base") == 1


def test_bad_edits_are_refused_with_the_param_named():
    g, n = morph_graph()
    g.set_params(n["base"], edit_vertices=[1, 2], edit_offsets=np.zeros((2, 3, 3)))
    with pytest.raises(ngm.NodeComputeError, match="edit_offsets"):
        _curves(g)
    g.set_params(n["base"], edit_vertices=[1, 1], edit_offsets=np.zeros((2, 2, 3)))
    with pytest.raises(ngm.NodeComputeError, match="listed twice"):
        _curves(g)


def test_base_curves_for_100k_vertices_build_in_under_half_a_second():
    v, f = grid(400, 250)
    g = ngm.Graph()
    src = g.add_node("morphtest.ArrayMesh", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", vertices=bent(v), faces=f)
    base = g.add_node("morph.BaseCurves", profile=[[0, 0.1, 0], [0, 0.1, 0]])
    g.connect(src, "mesh", base, "source")
    g.connect(dst, "mesh", base, "target")
    g.evaluate(base)
    best = np.inf
    for _ in range(3):
        g.evaluator.reset(base.id)
        t0 = time.perf_counter()
        g.evaluate(base)
        best = min(best, time.perf_counter() - t0)
    assert best < 0.5


def test_a_vertex_that_does_not_move_keeps_a_point_curve_in_chord_units():
    g, n = morph_graph()  # row z = 0 is the hinge: those vertices stay
    g.set_params(n["base"], edit_vertices=[5], edit_offsets=[[[0.0, 0.5, 0.5], [0, 0, 0]]])
    block = _curves(g).blocks[0]
    assert np.array_equal(block.points[5], np.repeat(block.points[5, :1], 4, axis=0))
    g.set_param(n["base"], "offset_units", "absolute")
    block = _curves(g).blocks[0]
    assert np.all(np.isfinite(block.points)) and not np.allclose(block.points[5, 1],
                                                                 block.points[5, 0])


def test_the_curve_block_keeps_its_point_sums_through_edits_bitwise_as_a_full_build():
    g, base, _v = _graph_for_sums()
    g.evaluate(base)
    g.set_param(base, "edit_vertices", [3, 17])
    g.set_param(base, "edit_offsets", [[[0.0, 0.1, 0.0], [0.0, 0.0, 0.2]],
                                       [[0.0, -0.1, 0.0], [0.1, 0.0, 0.0]]])
    block = g.evaluate(base).blocks[0]
    assert g.last_stats.rows("base") == 2
    np.testing.assert_allclose(block.sums, block.points.sum(axis=0), rtol=1e-13)
    incremental = block.sums.copy()
    g.evaluator.reset(base.id)
    assert np.array_equal(g.evaluate(base).blocks[0].sums, incremental)


def _graph_for_sums():
    from _morph_helpers import bent, grid

    import nodegraph_morph as ngm

    v, f = grid(40, 30)
    g = ngm.Graph()
    src = g.add_node("morphtest.ArrayMesh", name="src", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", name="dst", vertices=bent(v), faces=f)
    base = g.add_node("morph.BaseCurves", name="base", intermediate=2, up=(1, 0, 0))
    g.connect(src, "mesh", base, "source")
    g.connect(dst, "mesh", base, "target")
    return g, base, v

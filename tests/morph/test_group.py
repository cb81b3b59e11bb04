"""morph.Group: control curve = centroid, direct and space edits, hierarchy, incrementality."""

from __future__ import annotations

import numpy as np
import pytest
from _morph_helpers import bent, grid

import nodegraph_morph as ngm
from nodegraph_morph.fileformat import dumps, loads


def two_regions(mode: str = "direct", k_right: int = 2):
    """Grid split into left / right halves, each its own BaseCurves and Group, under a root."""
    v, f = grid(10, 8)
    g = ngm.Graph(settings={"frame_start": 1, "frame_end": 11})
    src = g.add_node("morphtest.ArrayMesh", name="src", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", name="dst", vertices=bent(v), faces=f)
    left_ids = np.flatnonzero(v[:, 0] < 0.5)
    right_ids = np.flatnonzero(v[:, 0] >= 0.5)
    nodes = {}
    for side, ids, k in (("left", left_ids, 2), ("right", right_ids, k_right)):
        base = g.add_node("morph.BaseCurves", name=f"base_{side}", vertices="indices",
                          indices=ids, intermediate=k, up=(1, 0, 0))
        g.connect(src, "mesh", base, "source")
        g.connect(dst, "mesh", base, "target")
        grp = g.add_node("morph.Group", name=f"grp_{side}", mode=mode)
        g.connect(base, "curves", grp, "members")
        nodes[side] = (base, grp, ids)
    root = g.add_node("morph.Group", name="root", mode=mode)
    g.connect(nodes["left"][1], "curves", root, "members")
    g.connect(nodes["right"][1], "curves", root, "members")
    morph = g.add_node("morph.CurveMorph", name="morph")
    g.connect(root, "curves", morph, "curves")
    return g, nodes, root, morph, v


def test_control_curve_is_the_centroid_and_the_edit_moves_interior_points_only():
    g, nodes, _root, _, _v = two_regions()
    before = g.evaluate(nodes["left"][1]).copy()  # outputs are updated in place: keep a copy
    ctrl = before.controls[nodes["left"][1].id]
    points = before.blocks[0].points
    assert np.allclose(ctrl.rest, points.mean(axis=0))
    g.set_param(nodes["left"][1], "edit", [[0, 0.2, 0], [0, 0.1, 0]])
    after = g.evaluate(nodes["left"][1])
    moved = after.blocks[0].points - points
    assert np.allclose(moved[:, 1], [0, 0.2, 0]) and np.allclose(moved[:, 2], [0, 0.1, 0])
    assert np.array_equal(after.blocks[0].points[:, [0, -1]], points[:, [0, -1]])
    assert np.allclose(after.controls[nodes["left"][1].id].points[1], ctrl.rest[1] + [0, .2, 0])


def test_every_curve_carries_its_group_path_and_the_controls_nest():
    g, nodes, root, _, _v = two_regions()
    out = g.evaluate(root)
    left, right = nodes["left"][1].id, nodes["right"][1].id
    assert [b.group_path for b in out.blocks] == [(left, root.id), (right, root.id)]
    assert out.controls[left].parent_path == (root.id,)
    assert out.controls[root.id].parent_path == ()
    assert out.controls[root.id].curve_count == 80


def test_direct_mode_refuses_members_with_different_point_counts():
    g, _nodes, root, _, _v = two_regions(k_right=3)
    with pytest.raises(ngm.NodeComputeError, match="use mode 'space'"):
        g.evaluate(root)


def test_space_mode_takes_members_of_different_point_counts_and_follows_rotation():
    g, _nodes, root, _, _v = two_regions(mode="space", k_right=3)
    rest = g.evaluate(root).copy()
    ctrl = rest.controls[root.id]
    assert ctrl.points.shape == (4, 3)
    # Rotate the control curve's interior about its chord: members swing with it.
    g.set_param(root, "edit", [[0, 0.3, 0], [0, 0.3, 0]])
    edited = g.evaluate(root)
    for b_rest, b_edit in zip(rest.blocks, edited.blocks, strict=True):
        assert np.array_equal(b_rest.points[:, [0, -1]], b_edit.points[:, [0, -1]])
        assert np.all(np.isfinite(b_edit.points))
        assert not np.allclose(b_rest.points, b_edit.points)


def test_space_mode_with_no_edit_passes_curves_through_unchanged():
    g, nodes, root, _, _v = two_regions(mode="space")
    members = g.evaluate(nodes["left"][1]).copy()
    out = g.evaluate(root)
    assert np.array_equal(out.blocks[0].points, members.blocks[0].points)


def test_displacement_weighting_pulls_the_control_curve_towards_the_dragged_member():
    g, nodes, root, _, _v = two_regions()
    g.set_param(nodes["left"][1], "edit", [[0, 1.0, 0], [0, 1.0, 0]])
    uniform = g.evaluate(root).controls[root.id].rest
    g.set_param(root, "centroid", "displacement")
    weighted = g.evaluate(root).controls[root.id].rest
    left = g.evaluate(nodes["left"][1]).controls[nodes["left"][1].id].points
    assert np.linalg.norm(weighted[1] - left[1]) < np.linalg.norm(uniform[1] - left[1])
    assert np.allclose(weighted[[0, -1]], uniform[[0, -1]])


def test_an_edit_of_one_group_leaves_its_sibling_rows_untouched_downstream():
    g, nodes, _root, morph, _v = two_regions()
    g.evaluate(morph, frame=6)
    g.set_param(nodes["left"][1], "edit", [[0, 0.2, 0], [0, 0.2, 0]])
    g.evaluate(morph, frame=6)
    stats = g.last_stats
    n_left = nodes["left"][2].size
    assert stats.rows("grp_left") == n_left
    assert stats.rows("root") == n_left
    assert stats.rows("morph") == n_left
    assert "grp_right" not in stats.computed and "base_right" not in stats.computed


def test_a_member_change_in_direct_mode_recomputes_only_that_member():
    g, nodes, root, morph, _v = two_regions()
    g.set_param(root, "edit", [[0, 0.1, 0], [0, 0.1, 0]])
    g.evaluate(morph, frame=6)
    g.set_params(nodes["right"][0], edit_vertices=[nodes["right"][2][7]],
                 edit_offsets=[[[0, 0.3, 0], [0, 0, 0]]])
    g.evaluate(morph, frame=6)
    assert g.last_stats.rows("root") == 1 and g.last_stats.rows("morph") == 1


def test_a_member_change_in_space_mode_moves_the_centroid_and_recomputes_the_group():
    g, nodes, root, morph, _v = two_regions(mode="space")
    g.set_param(root, "edit", [[0, 0.1, 0], [0, 0.1, 0]])
    g.evaluate(morph, frame=6)
    g.set_params(nodes["right"][0], edit_vertices=[nodes["right"][2][7]],
                 edit_offsets=[[[0, 0.3, 0], [0, 0, 0]]])
    g.evaluate(morph, frame=6)
    assert g.last_stats.rows("root") == 80  # the centroid moved: every member follows


def test_a_member_that_moves_other_vertices_with_the_same_count_is_picked_up():
    g, nodes, root, morph, _v = two_regions()
    left_base, right_base = nodes["left"][0], nodes["right"][0]
    g.set_param(left_base, "profile", [[0, 0.3, 0], [0, 0.3, 0]])
    g.evaluate(morph, frame=6)
    # Swap the two regions' vertex sets: same counts, same layout, other vertices.
    g.set_param(left_base, "indices", nodes["right"][2])
    g.set_param(right_base, "indices", nodes["left"][2])
    out = g.evaluate(morph, frame=6)
    fresh = loads(dumps(g)).evaluate("morph", frame=6)
    assert np.array_equal(out.vertices, fresh.vertices)
    ids = np.concatenate([b.vertex_ids for b in g.evaluate(root).blocks])
    assert np.array_equal(ids, np.concatenate([nodes["right"][2], nodes["left"][2]]))


def _column_bundle(mode: str):
    """Curves of one grid column (x = 0), all translated +1 in x: a bundle of parallel lines."""
    v, f = grid(6, 7)
    g = ngm.Graph()
    src = g.add_node("morphtest.ArrayMesh", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", vertices=v + [1.0, 0.0, 0.0], faces=f)
    column = np.flatnonzero(v[:, 0] == 0.0)
    base = g.add_node("morph.BaseCurves", vertices="indices", indices=column)
    g.connect(src, "mesh", base, "source")
    g.connect(dst, "mesh", base, "target")
    grp = g.add_node("morph.Group", name="bundle", mode=mode, alpha=0.0, up=(0, 1, 0))
    g.connect(base, "curves", grp, "members")
    return g, grp


def test_space_mode_members_keep_their_offset_rotated_with_the_control_curve():
    from nodegraph_morph.geometry import splines

    g, grp = _column_bundle("space")
    before = g.evaluate(grp).copy()
    rest = before.controls[grp.id].rest
    g.set_param(grp, "edit", [[0.0, 0.0, 0.4], [0.0, 0.0, 0.4]])  # bend in the xz plane
    after = g.evaluate(grp)
    edited = after.controls[grp.id].points
    u = np.array([1 / 3, 2 / 3])
    c0 = splines.evaluate(rest, u, "catmull-rom")
    c1 = splines.evaluate(edited, u, "catmull-rom")
    t1 = splines.derivative(edited, u, "catmull-rom")
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    p0 = before.blocks[0].points[:, 1:3]
    p1 = after.blocks[0].points[:, 1:3]
    off0, off1 = p0 - c0, p1 - c1
    assert np.allclose(np.linalg.norm(off1, axis=2), np.linalg.norm(off0, axis=2))
    assert np.allclose(np.einsum("mjk,jk->mj", off1, t1), 0.0, atol=1e-9)  # still across it
    assert np.max(np.abs(np.einsum("mjk,jk->mj", off1, [[1, 0, 0], [1, 0, 0]]))) > 0.01


def test_direct_mode_translates_members_without_rotating_them():
    g, grp = _column_bundle("direct")
    before = g.evaluate(grp).copy()
    g.set_param(grp, "edit", [[0.0, 0.0, 0.4], [0.0, 0.0, 0.4]])
    after = g.evaluate(grp)
    moved = after.blocks[0].points[:, 1:3] - before.blocks[0].points[:, 1:3]
    assert np.allclose(moved, [0.0, 0.0, 0.4])


def test_space_mode_warns_when_up_runs_along_the_control_curve():
    g, grp = _column_bundle("space")
    g.evaluate(grp)
    assert g.evaluator.warnings.get(grp.id, []) == []  # up = y, the curves run along x
    g.set_param(grp, "up", (1.0, 0.02, 0.0))
    g.evaluate(grp)
    (warning,) = g.evaluator.warnings[grp.id]
    assert "param 'up'" in warning and "choose an up across the curve" in warning
    g.set_param(grp, "edit", [[0.0, 0.0, 0.1], [0.0, 0.0, 0.1]])
    g.evaluate(grp)
    assert len(g.evaluator.warnings[grp.id]) == 1  # still there after an unrelated edit


def test_a_direct_group_edit_moves_no_point_data_until_it_is_read():
    g, nodes, root, morph, _v = two_regions()
    g.evaluate(morph)
    g.set_param(nodes["left"][1], "edit", [[0, 0.2, 0], [0, 0.1, 0]])
    g.evaluate(morph)
    out = g.evaluate(root)
    left = out.blocks[0]
    assert "points" not in left.__dict__        # the morph read only the rows it needed
    base = g.evaluate(nodes["left"][0]).blocks[0]
    assert left.base is base                    # one offset over the base curves
    assert np.allclose(left.points[:, 1] - base.points[:, 1], [0, 0.2, 0])


def test_group_centroids_come_from_the_members_sums_and_match_their_points():
    g, nodes, root, _morph, _v = two_regions()
    g.set_param(nodes["left"][1], "edit", [[0, 0.2, 0], [0, 0.1, 0]])
    g.set_param(root, "edit", [[0.1, 0, 0], [0, 0, 0.3]])
    out = g.evaluate(root)
    members = np.concatenate([b.points for b in g.evaluate(nodes["left"][1]).blocks]
                             + [b.points for b in g.evaluate(nodes["right"][1]).blocks])
    ctrl = out.controls[root.id]
    np.testing.assert_allclose(ctrl.rest, members.mean(axis=0), rtol=0, atol=1e-12)
    for block in out.blocks:
        np.testing.assert_allclose(block.sums, block.points.sum(axis=0), rtol=0, atol=1e-10)

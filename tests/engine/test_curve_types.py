"""Curve blocks on edges: copies with new points keep their structure, and say so cheaply."""

from __future__ import annotations

import numpy as np

from nodegraph_morph.types import CurveBlock, CurveSet


def _block(count: int = 5, points: int = 4) -> CurveBlock:
    rng = np.random.default_rng(0)
    return CurveBlock(np.arange(count), rng.random((count, points, 3)), "catmull-rom",
                      {"alpha": 0.5}, ("leaf",), "base")


def test_a_copy_with_new_points_has_the_same_signature_without_recomputing_it():
    block = _block()
    signature = block.signature
    moved = block.with_points(block.points + 1.0)
    assert moved.__dict__.get("signature") is signature   # carried over, not rebuilt
    assert moved.signature == CurveBlock(moved.vertex_ids, moved.points, moved.kind,
                                         moved.shape, moved.group_path, moved.origin).signature


def test_a_copy_into_another_group_or_point_count_gets_its_own_signature():
    block = _block()
    _ = block.signature
    regrouped = block.with_points(block.points, group_path=("leaf", "root"))
    assert regrouped.signature != block.signature
    assert regrouped.signature[4] == ("leaf", "root")
    longer = block.with_points(np.zeros((5, 6, 3)))
    assert longer.signature[1] == 6 and longer.signature != block.signature


def test_a_curve_set_copy_owns_its_points_and_keeps_its_structure():
    curves = CurveSet((_block(),), {}, 5)
    copy = curves.copy()
    copy.blocks[0].points[:] = 0.0
    assert np.any(curves.blocks[0].points != 0.0)
    assert copy.signature() == curves.signature()


def test_an_offset_block_is_its_base_moved_by_one_offset_per_point_read_lazily():
    from nodegraph_morph.types import OffsetCurveBlock

    base = _block()
    lift = np.array([[-0.0, -0.0, -0.0], [0.0, 0.5, 0.0], [0.0, 0.25, 0.0], [-0.0, -0.0, -0.0]])
    lifted = OffsetCurveBlock(base, lift, ("leaf", "mid"))
    assert lifted.point_count == 4 and "points" not in lifted.__dict__   # nothing computed
    assert np.array_equal(lifted.rows_points(slice(1, 3)), base.points[1:3] + lift)
    assert "points" not in lifted.__dict__
    assert np.array_equal(lifted.points, base.points + lift)
    assert np.array_equal(lifted.points[:, [0, -1]], base.points[:, [0, -1]])  # ends bitwise
    assert lifted.signature == base.with_points(base.points, ("leaf", "mid")).signature


def test_nested_offsets_add_up_on_one_plain_base_and_carry_the_sums():
    from nodegraph_morph.types import OffsetCurveBlock

    plain = _block()
    base = CurveBlock(plain.vertex_ids, plain.points, plain.kind, plain.shape, ("leaf",),
                      plain.origin, plain.points.sum(axis=0))
    inner = OffsetCurveBlock(base, np.full((4, 3), 0.5), ("leaf", "mid"))
    outer = OffsetCurveBlock(inner, np.full((4, 3), 0.25), ("leaf", "mid", "root"))
    assert outer.base is base and np.array_equal(outer.offset, np.full((4, 3), 0.75))
    assert np.allclose(outer.points, base.points + 0.75)
    assert np.allclose(outer.sums, outer.points.sum(axis=0))
    assert OffsetCurveBlock(plain, np.zeros((4, 3)), ("g",)).sums is None

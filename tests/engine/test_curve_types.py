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

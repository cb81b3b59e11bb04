"""The sketch math: arc-length curve tables, binding, the end fade, rotation tables."""

from __future__ import annotations

import numpy as np
import pytest

from nodegraph_morph.geometry import sketch as sk
from nodegraph_morph.geometry import splines

WAVY = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, -0.5], [3.0, 0.5], [4.0, 0.0]])


def rotation_matrix(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def quaternion_matrix(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


# -- curve tables -----------------------------------------------------------------------------
def test_a_curve_table_samples_the_tripled_end_bspline_equally_in_arc_length():
    table = sk.curve_table(WAVY, intervals=256)
    np.testing.assert_array_equal(table.points[0], WAVY[0])  # through the end points, bitwise
    np.testing.assert_array_equal(table.points[-1], WAVY[-1])
    np.testing.assert_allclose(table.points, splines.evaluate(WAVY, table.u, "bspline"))
    steps = np.linalg.norm(np.diff(table.points, axis=0), axis=1)
    np.testing.assert_allclose(steps, table.length / 256, rtol=1e-3)
    fine = sk.curve_table(WAVY)  # the default 1024 intervals
    steps = np.linalg.norm(np.diff(fine.points, axis=0), axis=1)
    np.testing.assert_allclose(steps, fine.length / 1024, rtol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(table.tangents, axis=1), 1.0)


def test_the_end_tangents_follow_the_end_segments():
    table = sk.curve_table(WAVY)
    first = (WAVY[1] - WAVY[0]) / np.linalg.norm(WAVY[1] - WAVY[0])
    last = (WAVY[-1] - WAVY[-2]) / np.linalg.norm(WAVY[-1] - WAVY[-2])
    np.testing.assert_allclose(table.tangents[0], first, atol=1e-9)
    np.testing.assert_allclose(table.tangents[-1], last, atol=1e-9)


def test_a_straight_polyline_gives_a_straight_curve_of_the_same_length():
    line = np.column_stack([np.linspace(0, 3, 5), np.zeros(5), np.zeros(5)])
    table = sk.curve_table(line)
    assert table.length == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(table.points[:, 0], np.linspace(0, 3, table.intervals + 1),
                               atol=1e-6)


def test_repeated_points_and_a_fold_back_give_finite_tables():
    doubled = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    folded = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    for line in (doubled, folded):
        table = sk.curve_table(line)
        assert np.isfinite(table.points).all() and np.isfinite(table.tangents).all()
        np.testing.assert_allclose(np.linalg.norm(table.tangents, axis=1), 1.0)


def test_a_curve_needs_two_points_and_some_length():
    with pytest.raises(ValueError, match="at least 2 points"):
        sk.curve_table(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="zero length"):
        sk.curve_table(np.ones((4, 2)))


# -- binding ------------------------------------------------------------------------------------
def test_binding_finds_the_closest_point_and_its_arc_length_fraction():
    line = np.column_stack([np.linspace(0, 4, 5), np.zeros(5)])
    table = sk.curve_table(line)
    queries = np.array([[1.0, 0.5], [3.3, -0.2], [5.0, 1.0], [-1.0, 0.0]])
    b = sk.bind(table, queries)
    np.testing.assert_allclose(b.sigma, [0.25, 3.3 / 4, 1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(b.anchor, [[1.0, 0.0], [3.3, 0.0], [4.0, 0.0], [0.0, 0.0]],
                               atol=1e-5)
    np.testing.assert_allclose(b.distance, [0.5, 0.2, np.sqrt(2.0), 1.0], atol=1e-5)
    np.testing.assert_allclose(b.sigma, (b.index + b.weight) / table.intervals)
    assert b.u[2] == 1.0 and b.u[3] == 0.0


def test_binding_to_a_curved_reference_is_the_true_closest_point():
    table = sk.curve_table(WAVY)
    rng = np.random.default_rng(3)
    queries = rng.uniform([0, -1], [4, 1], (200, 2))
    b = sk.bind(table, queries)
    dense = splines.evaluate(WAVY, np.linspace(0, 1, 20001), "bspline")
    truth = np.linalg.norm(queries[:, None] - dense[None], axis=2).min(axis=1)
    np.testing.assert_allclose(b.distance, truth, atol=1e-5)


# -- the end fade ---------------------------------------------------------------------------------
def test_the_rotation_weight_is_zero_at_an_anchored_end_and_one_past_the_fade():
    h = sk.fade_weights(1000, 0.2, (1.0, 1.0))
    sigma = np.arange(1001) / 1000
    assert h[0] == 0.0 and h[-1] == 0.0
    np.testing.assert_allclose(h[(sigma >= 0.2) & (sigma <= 0.8)], 1.0, rtol=1e-14)
    assert np.all(np.diff(h[:201]) >= 0)
    assert h[1] < 1e-5  # smootherstep starts flat: no kink in the rotation
    free = sk.fade_weights(1000, 0.2, (0.0, 1.0))
    assert free[0] == 1.0 and free[-1] == 0.0
    np.testing.assert_array_equal(sk.fade_weights(10, 0.0, (1.0, 1.0)), 1.0)


def test_an_end_is_anchored_in_proportion_to_how_little_it_moved():
    ref = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert sk.anchor_strengths(ref, ref, 0.5) == (1.0, 1.0)
    moved = ref + [[0.1, 0.0], [0.0, 0.0], [0.6, 0.0]]
    start, end = sk.anchor_strengths(ref, moved, 0.5)
    assert 0.0 < start < 1.0 and end == 0.0
    assert sk.anchor_strengths(ref, ref, 0.0) == (0.0, 0.0)


# -- 2D tables ------------------------------------------------------------------------------------
def test_an_unchanged_curve_gives_exactly_zero_tables():
    table = sk.curve_table(WAVY)
    same = sk.curve_table(WAVY.copy())
    moved, angle = sk.screen_tables(table, same, sk.fade_weights(table.intervals, 0.25, (1, 1)))
    assert not moved.any() and not angle.any()
    offsets = np.random.default_rng(0).normal(size=(50, 2))
    index = np.arange(50) * 20
    out = sk.displacements_2d(index, np.full(50, 0.3), offsets, moved, angle)
    assert not out.any()


def test_turning_the_whole_polyline_turns_every_sample_by_the_same_angle():
    angle = np.radians(200.0)  # more than half a turn
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    ref = sk.curve_table(WAVY)
    dfm = sk.curve_table(WAVY @ turn.T)
    moved, change = sk.screen_tables(ref, dfm, np.ones(ref.intervals + 1))
    wrapped = angle - 2 * np.pi  # brought into (-pi, pi] at the start
    np.testing.assert_allclose(change, wrapped, atol=1e-6)
    np.testing.assert_allclose(moved, dfm.points - ref.points)


def test_the_2d_rotation_of_offsets_is_exact_for_small_angles():
    offsets = np.array([[1.0, 0.0], [0.0, 2.0]])
    tiny = np.full(2, 1e-10)
    turned = sk.apply_rotation_2d(offsets, tiny)
    np.testing.assert_allclose(turned, [[-5e-21, 1e-10], [-2e-10, -1e-20]], rtol=1e-6)


# -- 3D frames ----------------------------------------------------------------------------
def test_the_minimal_rotation_takes_a_to_b_about_their_common_normal():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(20, 3))
    b = rng.normal(size=(20, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    b[0] = -a[0]  # a half turn
    q = sk.minimal_rotation(a, b)
    for qi, ai, bi in zip(q, a, b, strict=True):
        np.testing.assert_allclose(quaternion_matrix(qi) @ ai, bi, atol=1e-12)


def test_transport_along_a_planar_curve_only_turns_about_the_plane_normal():
    table = sk.curve_table(np.column_stack([WAVY, np.zeros(len(WAVY))]))
    frames = sk.transport(table.tangents)
    np.testing.assert_allclose(frames[:, 1:3], 0.0, atol=1e-12)  # axis along z only
    turned = np.stack([quaternion_matrix(q) @ table.tangents[0] for q in frames])
    np.testing.assert_allclose(turned, table.tangents, atol=1e-9)


def test_a_rigidly_rotated_space_curve_gives_that_rotation_everywhere():
    helix = np.column_stack([np.cos(np.linspace(0, 4, 8)), np.sin(np.linspace(0, 4, 8)),
                             np.linspace(0, 2, 8)])
    rotation = rotation_matrix([1.0, 2.0, 0.5], 1.1)
    ref = sk.curve_table(helix)
    dfm = sk.curve_table(helix @ rotation.T)
    moved, quats = sk.world_tables(ref, dfm, np.ones(ref.intervals + 1))
    for q in quats[::64]:
        np.testing.assert_allclose(quaternion_matrix(q), rotation, atol=1e-9)
    np.testing.assert_allclose(moved, dfm.points - ref.points)
    half = sk.world_tables(ref, dfm, np.full(ref.intervals + 1, 0.5))[1]
    np.testing.assert_allclose(quaternion_matrix(half[0]) @ quaternion_matrix(half[0]),
                               quaternion_matrix(quats[0]), atol=1e-9)


def test_an_unchanged_space_curve_gives_exactly_the_identity():
    curve = np.column_stack([WAVY, np.linspace(0, 1, len(WAVY))])
    ref = sk.curve_table(curve)
    moved, quats = sk.world_tables(ref, sk.curve_table(curve.copy()),
                                   sk.fade_weights(ref.intervals, 0.25, (1, 1)))
    assert not moved.any()
    np.testing.assert_array_equal(quats, np.tile([1.0, 0.0, 0.0, 0.0], (ref.intervals + 1, 1)))
    offsets = np.random.default_rng(0).normal(size=(30, 3))
    out = sk.displacements_3d(np.arange(30) * 30, np.full(30, 0.7), offsets, moved, quats)
    assert not out.any()

"""Quality of the sketch deformation on a generated cylinder: rotation (not shear) in a
90-degree bend, exact identity, rigid translation, no gap at the ROI border, depth kept,
stretch, and chained nodes from different views."""

from __future__ import annotations

import numpy as np
import pytest
from _graphs import FRONT, axis_line, px, quarter_bend, sketch_graph
from _shapes import cylinder

from nodegraph_morph.geometry.camera import View
from nodegraph_morph.graph import Graph

PERSPECTIVE = {**FRONT, "projection": "perspective", "fov": 45.0,
               "eye": [1.6, 0.0, 6.0], "target": [1.6, 0.0, 0.0]}


@pytest.fixture(scope="module")
def shape():
    return cylinder()


def lift(xy, z=0.0):
    """World (x, y) points (n, 2) -> (n, 3) at height z."""
    xy = np.asarray(xy, dtype=float)
    return np.column_stack([xy, np.full(len(xy), z)])


def polylines(mode, reference_xy, deformed_xy):
    """Params (view, reference, deformed, space) for world-plane (x, y) polylines."""
    if mode == "world":
        return {"view": FRONT, "space": "world", "reference": lift(reference_xy),
                "deformed": lift(deformed_xy)}
    setup = FRONT if mode == "orthographic" else PERSPECTIVE
    view = View.from_dict(setup)
    return {"view": setup, "reference": view.project(lift(reference_xy))[0],
            "deformed": view.project(lift(deformed_xy))[0]}


def whole_rings(shape, mask):
    """Indices of the rings whose vertices are all in ``mask``."""
    return [i for i in range(len(shape.x)) if mask[shape.ring_rows(i)].all()]


def ring_radii(shape, vertices, rings):
    """(rings, segments) distance of each ring vertex to its ring's centroid."""
    return np.stack([np.linalg.norm(vertices[r] - vertices[r].mean(0), axis=1)
                     for r in map(shape.ring_rows, rings)])


def distance_to_polyline(points, line):
    """Distance (N,) from points (N, 3) to a polyline (m, 3)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.einsum("nmk,mk->nm", points[:, None] - a, ab) / np.einsum("mk,mk->m", ab, ab)
    closest = a + np.clip(t, 0, 1)[..., None] * ab
    return np.linalg.norm(points[:, None] - closest, axis=2).min(axis=1)


def axis_radius_error(shape, vertices, rings):
    """Largest relative error of the distance of ring vertices to the axis through the
    ring centroids: it catches shear, where rings translate but do not turn with the axis."""
    centroids = np.stack([vertices[shape.ring_rows(i)].mean(0) for i in range(len(shape.x))])
    rows = np.concatenate([shape.ring_rows(i) for i in rings])
    d = distance_to_polyline(vertices[rows], centroids)
    return float(np.abs(d / shape.radius - 1.0).max())


# -- rotation, not shear --------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["orthographic", "perspective", "world"])
def test_a_90_degree_bend_keeps_every_cross_section_radius_within_2_percent(shape, mode):
    reference = axis_line(0.0, 4.2, 9)  # past the tip: the whole end of the cylinder bends
    deformed = quarter_bend(reference)
    if mode == "world":  # bend towards the viewer, out of the view plane
        params = {"view": FRONT, "space": "world", "reference": lift(reference),
                  "deformed": np.column_stack([deformed[:, 0], np.zeros(9), deformed[:, 1]])}
    else:
        params = polylines(mode, reference, deformed)
    graph, _, node = sketch_graph(shape.mesh, **params)
    out = graph.evaluate(node)
    roi = out.attributes["roi"]
    rings = whole_rings(shape, roi)
    assert len(rings) > 70
    radii = ring_radii(shape, out.vertices, rings)
    assert np.abs(radii / shape.radius - 1.0).max() < 0.02
    assert axis_radius_error(shape, out.vertices, rings) < 0.02
    # the tip really turned by 90 degrees: its ring now faces +y (or +z in world mode)
    tip = out.vertices[shape.ring_rows(len(shape.x) - 1)]
    normal = np.linalg.svd(tip - tip.mean(0))[2][-1]
    assert abs(normal[2 if mode == "world" else 1]) > 0.99
    # the same measure fails for shear: rings moved with the axis but not turned
    sheared = shape.mesh.vertices.copy()
    for i in rings:
        r = shape.ring_rows(i)
        sheared[r] += out.vertices[r].mean(0) - shape.mesh.vertices[r].mean(0)
    assert axis_radius_error(shape, sheared, rings) > 0.2


# -- identity and rigid motion --------------------------------------------------------------
@pytest.mark.parametrize("mode", ["orthographic", "perspective", "world"])
def test_a_deformed_polyline_equal_to_the_reference_returns_the_input_exactly(shape, mode):
    reference = axis_line(0.0, 3.0, 7)
    params = polylines(mode, reference, reference)
    graph, _, node = sketch_graph(shape.mesh, **params)
    out = graph.evaluate(node)
    assert out.attributes["roi"].sum() > 1000
    assert np.array_equal(out.vertices, shape.mesh.vertices)
    graph.set_param(node, "deformed", params["deformed"] + 1.0)  # then back, as in a drag
    graph.evaluate(node)
    graph.set_param(node, "deformed", params["deformed"])
    assert np.array_equal(graph.evaluate(node).vertices, shape.mesh.vertices)


@pytest.mark.parametrize("mode", ["orthographic", "perspective", "world"])
def test_translating_the_whole_deformed_polyline_translates_the_roi_rigidly(shape, mode):
    reference = axis_line(0.0, 3.0, 7)
    params = polylines(mode, reference, reference + [0.3, 0.5])
    graph, _, node = sketch_graph(shape.mesh, **params)
    out = graph.evaluate(node)
    roi = out.attributes["roi"]
    moved = out.vertices[roi] - shape.mesh.vertices[roi]
    np.testing.assert_allclose(moved, np.broadcast_to(moved[0], moved.shape), atol=1e-9)
    if mode != "perspective":  # in perspective the plane of the limb moves by a scaled amount
        np.testing.assert_allclose(moved[0], [0.3, 0.5, 0.0], atol=1e-9)
    else:
        assert np.linalg.norm(moved[0]) > 0.3 and abs(moved[0, 2]) < 1e-9
    np.testing.assert_array_equal(out.vertices[~roi], shape.mesh.vertices[~roi])


def test_a_world_translation_in_depth_moves_the_roi_rigidly_too(shape):
    reference = lift(axis_line(0.0, 3.0, 7))
    graph, _, node = sketch_graph(shape.mesh, space="world", reference=reference,
                                  deformed=reference + [0.2, -0.1, 0.7])
    out = graph.evaluate(node)
    roi = out.attributes["roi"]
    np.testing.assert_allclose(out.vertices[roi] - shape.mesh.vertices[roi],
                               np.broadcast_to([0.2, -0.1, 0.7], (roi.sum(), 3)), atol=1e-12)


# -- the ROI border ---------------------------------------------------------------------------
def border_edges(shape, roi):
    f = shape.mesh.faces
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    return e[roi[e[:, 0]] != roi[e[:, 1]]]


def border_gap(shape, params, **extra):
    """(largest gap at the ROI border, largest border-vertex move, largest move)."""
    graph, _, node = sketch_graph(shape.mesh, **params, **extra)
    out = graph.evaluate(node)
    roi = out.attributes["roi"]
    v0, v = shape.mesh.vertices, out.vertices
    edges = border_edges(shape, roi)
    assert len(edges) > 0
    gap = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1) - np.linalg.norm(
        v0[edges[:, 0]] - v0[edges[:, 1]], axis=1)
    inner = np.where(roi[edges[:, 0]], edges[:, 0], edges[:, 1])
    moved = np.linalg.norm(v - v0, axis=1)
    return gap.max(), moved[inner].max(), moved.max()


@pytest.mark.parametrize("mode", ["orthographic", "perspective", "world"])
def test_with_the_end_points_in_place_there_is_no_gap_at_the_roi_border(shape, mode):
    reference = axis_line(0.0, 3.0, 7)
    deformed = reference.copy()
    deformed[1:-1, 1] += [0.3, 0.7, 0.9, 0.7, 0.3]  # the end tangents turn as well
    params = polylines(mode, reference, deformed)
    gap, border_move, largest_move = border_gap(shape, params)
    assert largest_move > 0.8  # a real bend
    assert gap < shape.mean_edge_length
    assert border_move < 0.05 * largest_move  # no step: the border hardly moves
    if mode == "orthographic":  # the border rings lie on the cutting planes: exactly still
        assert border_move == 0.0
    # without the fade the turned end tangents would open the border
    assert border_gap(shape, params, fade=0.0)[0] > shape.mean_edge_length


def ring_moves(shape, **params):
    graph, _, node = sketch_graph(shape.mesh, **params)
    out = graph.evaluate(node)
    moved = np.linalg.norm(out.vertices - shape.mesh.vertices, axis=1)
    return np.array([moved[shape.ring_rows(i)].max() for i in range(len(shape.x))])


def test_the_deformation_fades_in_without_a_step_from_an_anchored_end(shape):
    reference = axis_line(0.0, 3.0, 7)
    deformed = reference.copy()
    deformed[1, 1] += 0.4  # only the second point moves: the end tangent turns by ~39 degrees
    params = {"reference": px(reference), "deformed": px(deformed)}
    per_ring = ring_moves(shape, **params)
    first = int(np.argmin(np.abs(shape.x - 0.0)))  # the ring on the first cutting plane
    assert per_ring[first] == 0.0 and per_ring.max() > 0.25
    steps = np.diff(per_ring)
    # the move into the ROI grows no faster across the border than it does inside
    assert steps[first] <= 1.5 * steps[first + 1:first + 5].max()
    assert np.abs(np.diff(steps)).max() <= 1.5 * np.abs(steps).max()
    # without the fade, the border ring would jump with the turned end tangent
    no_fade = ring_moves(shape, fade=0.0, **params)
    assert no_fade[first] > 5 * np.diff(no_fade)[first + 1:first + 5].max()


# -- depth and stretch ----------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["orthographic", "perspective"])
def test_screen_mode_keeps_every_vertex_depth(shape, mode):
    reference = axis_line(0.0, 4.2, 9)
    params = polylines(mode, reference, quarter_bend(reference))
    graph, _, node = sketch_graph(shape.mesh, **params)
    out = graph.evaluate(node)
    view = View.from_dict(params["view"])
    before = view.project(shape.mesh.vertices)[1]
    after = view.project(out.vertices)[1]
    np.testing.assert_allclose(after, before, atol=1e-9)


def test_lengthening_the_polyline_stretches_the_limb_along_the_curve_only(shape):
    reference = axis_line(0.0, 4.2, 9)
    longer = reference * [1.5, 1.0]  # first point fixed at x = 0, the rest 1.5 times as far
    graph, _, node = sketch_graph(shape.mesh, reference=px(reference), deformed=px(longer))
    out = graph.evaluate(node)
    rings = whole_rings(shape, out.attributes["roi"])
    centres = np.stack([out.vertices[shape.ring_rows(i)].mean(0) for i in rings])
    np.testing.assert_allclose(centres[:, 0], 1.5 * shape.x[rings], atol=2e-3)
    np.testing.assert_allclose(ring_radii(shape, out.vertices, rings), shape.radius, rtol=1e-9)


# -- several nodes, several views -----------------------------------------------------------
TOP = {**FRONT, "eye": [0.0, 10.0, 0.0], "up": [0.0, 0.0, -1.0]}  # image x = +x, image y = +z


def test_sketch_nodes_chain_from_different_views_into_a_3d_result(shape):
    reference = axis_line(1.0, 4.2, 9)
    lifted = quarter_bend(reference)  # 90 degrees, then halved into 45 degrees
    half = reference + 0.5 * (lifted - reference)
    graph = Graph()
    source = graph.add_node("sketchtest.ArrayMesh", name="source", vertices=shape.mesh.vertices,
                            faces=shape.mesh.faces)
    side = graph.add_node("sketch.SketchDeform", name="lift", view=FRONT, reference=px(reference),
                          deformed=px(half))
    graph.connect(source, "mesh", side, "mesh")
    after_lift = graph.evaluate(side)
    # seen from the top, swing the lifted part sideways about its root by 30 degrees
    top = View.from_dict(TOP)
    roi = after_lift.attributes["roi"]
    axis_rows = [shape.ring_rows(i) for i in whole_rings(shape, roi)]
    axis = np.stack([after_lift.vertices[r].mean(0) for r in axis_rows])
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(axis, axis=0), axis=1))])
    picks = np.interp(np.linspace(0, along[-1], 6), along, np.arange(len(axis)))
    stroke = np.stack([axis[round(i)] for i in picks])
    stroke[-1] = axis[-1] + (axis[-1] - axis[-2]) * 4  # past the tip
    top_reference = top.project(stroke)[0]
    angle = np.radians(30.0)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    top_deformed = (top_reference - top_reference[0]) @ turn.T + top_reference[0]
    swing = graph.add_node("sketch.SketchDeform", name="swing", view=TOP,
                           reference=top_reference, deformed=top_deformed)
    graph.connect(side, "mesh", swing, "mesh")
    out = graph.evaluate(swing)
    tip = shape.ring_rows(len(shape.x) - 1)
    lifted_by = after_lift.vertices[tip].mean(0) - shape.mesh.vertices[tip].mean(0)
    swung_by = out.vertices[tip].mean(0) - after_lift.vertices[tip].mean(0)
    assert lifted_by[1] > 0.5 and abs(lifted_by[2]) < 1e-9  # the front view moves in x, y
    assert abs(swung_by[2]) > 0.3 and abs(swung_by[1]) < 1e-9  # the top view moves in x, z
    final = out.vertices[tip].mean(0) - shape.mesh.vertices[tip].mean(0)
    assert abs(final[1]) > 0.5 and abs(final[2]) > 0.3  # a bend out of any single plane
    both = whole_rings(shape, roi & out.attributes["roi"])
    assert len(both) > 20
    assert np.abs(ring_radii(shape, out.vertices, both) / shape.radius - 1).max() < 0.02


def rigid_fit_residual(before, after):
    """Largest distance between ``after`` and the best rigid motion of ``before`` (Kabsch)."""
    a, b = before - before.mean(0), after - after.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return float(np.linalg.norm(a @ rotation.T - b, axis=1).max())


def test_turning_the_whole_world_polyline_turns_the_roi_rigidly(shape):
    reference = lift(axis_line(0.0, 3.0, 7))
    angle = np.radians(50.0)
    turn = np.array([[np.cos(angle), 0.0, np.sin(angle)], [0.0, 1.0, 0.0],
                     [-np.sin(angle), 0.0, np.cos(angle)]])
    pivot = np.array([1.5, 0.0, 2.0])  # off the polyline: all of it moves far
    deformed = (reference - pivot) @ turn.T + pivot
    graph, _, node = sketch_graph(shape.mesh, space="world", reference=reference,
                                  deformed=deformed)
    out = graph.evaluate(node)
    roi = out.attributes["roi"]
    assert np.linalg.norm(out.vertices[roi] - shape.mesh.vertices[roi], axis=1).min() > 0.5
    assert rigid_fit_residual(shape.mesh.vertices[roi], out.vertices[roi]) < 1e-9

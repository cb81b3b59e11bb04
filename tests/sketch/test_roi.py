"""Region-of-interest pieces: edges, visibility, seed, cutting planes, flood fill."""

from __future__ import annotations

import numpy as np
import pytest
from _shapes import cylinder

from nodegraph_morph.geometry import roi
from nodegraph_morph.geometry.camera import View

FRONT = {"eye": [0, 0, 10], "target": [0, 0, 0], "up": [0, 1, 0],
         "projection": "orthographic", "ortho_height": 6.0, "width": 800, "height": 600}


def two_squares(depths=(1.0, 2.0)):
    """Two unit squares facing +z, one behind the other, at z = 10 - depth (seen from z = 10)."""
    quad = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    vertices = np.vstack([np.column_stack([quad, np.full(4, 10.0 - d)]) for d in depths])
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    return vertices, faces


def test_mesh_edges_are_the_unique_undirected_edges():
    shape = cylinder(rings=5, segments=8)
    edges = roi.mesh_edges(shape.mesh.faces, shape.mesh.vertex_count)
    v, f = shape.mesh.vertex_count, shape.mesh.face_count
    assert edges.shape[0] == v + f - 2  # Euler: a closed genus-0 surface
    assert (edges[:, 0] < edges[:, 1]).all()
    assert np.unique(edges, axis=0).shape == edges.shape


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_front_depth_is_the_nearest_surface_under_a_pixel(projection):
    view = View.from_dict({**FRONT, "projection": projection, "fov": 30.0})
    vertices, faces = two_squares()
    pixels, depth, valid = view.project(vertices)
    inside, outside = view.project([[0.3, -0.2, 9.0], [5.0, 5.0, 9.0]])[0]
    front = roi.front_depth(pixels, depth, valid, faces, [inside, outside],
                            perspective=view.perspective)
    np.testing.assert_allclose(front[0], 1.0)
    assert front[1] == np.inf


def test_the_far_side_of_a_cylinder_is_hidden_and_the_near_side_visible():
    shape = cylinder(radius=0.5, rings=11, segments=24)
    view = View.from_dict(FRONT)
    pixels, depth, valid = view.project(shape.mesh.vertices)
    ring = shape.ring_rows(5)
    z = shape.mesh.vertices[ring, 2]
    seen = roi.visible(pixels, depth, valid, shape.mesh.faces, ring, perspective=False,
                       tolerance=1e-6)
    assert seen[z > 0.1].all()
    assert not seen[z < -0.1].any()


def test_the_seed_is_the_nearest_visible_vertex_and_none_off_the_mesh():
    shape = cylinder(radius=0.5, rings=11, segments=24)
    view = View.from_dict(FRONT)
    v = shape.mesh.vertices
    pixels, depth, valid = view.project(v)
    at = view.project([[1.0, 0.0, 0.0]])[0][0]  # over the axis: front and back project there
    seed = roi.pick_seed(pixels, depth, valid, shape.mesh.faces, at, 30.0, perspective=False,
                         tolerance=1e-6)
    assert seed is not None and v[seed, 2] > 0.4  # the front one
    visible_ones = roi.visible(pixels, depth, valid, shape.mesh.faces, np.arange(len(v)),
                               perspective=False, tolerance=1e-6)
    nearest = np.linalg.norm(pixels[visible_ones] - at, axis=1).min()
    assert np.linalg.norm(pixels[seed] - at) == nearest
    off = view.project([[1.0, 2.0, 0.0]])[0][0]
    assert roi.pick_seed(pixels, depth, valid, shape.mesh.faces, off, 30.0, perspective=False,
                         tolerance=1e-6) is None


def test_the_seed_can_be_the_visible_vertex_nearest_a_point_in_space():
    shape = cylinder(radius=0.5, rings=11, segments=24)
    view = View.from_dict(FRONT)
    v = shape.mesh.vertices
    pixels, depth, valid = view.project(v)
    target = np.array([1.0, 0.45, 0.0])
    at = view.project(target[None])[0][0]
    seed = roi.pick_seed(pixels, depth, valid, shape.mesh.faces, at, 80.0, perspective=False,
                         tolerance=1e-6, points=v, at_point=target)
    seen = roi.visible(pixels, depth, valid, shape.mesh.faces, [seed], perspective=False,
                       tolerance=1e-6)
    assert seen[0]
    assert abs(v[seed, 1]) > 0.35  # up at the top, nearest in space, not nearest in pixels


def test_cutting_planes_keep_the_side_the_polyline_lies_on():
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.0, 2.0]])
    points = np.array([[-0.1, 0.0], [0.0, 1.5], [1.0, 0.5], [3.0, 2.0], [3.0, 2.1], [0.5, -3]])
    inside = roi.between_cutting_planes(points, line)
    # first plane x >= 0, last plane y <= 2
    assert inside.tolist() == [False, True, True, True, False, True]


def test_cutting_planes_skip_repeated_points_and_refuse_a_zero_length_polyline():
    line = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    start, end = roi.end_directions(line)
    np.testing.assert_array_equal(start, [1.0, 0.0])
    np.testing.assert_array_equal(end, [1.0, 0.0])
    with pytest.raises(ValueError, match="zero length"):
        roi.end_directions(np.zeros((3, 2)))


def test_flood_fill_stays_inside_the_allowed_vertices_connected_to_the_seed():
    shape = cylinder(rings=21, segments=8)
    v = shape.mesh.vertices
    edges = roi.mesh_edges(shape.mesh.faces, shape.mesh.vertex_count)
    allowed = (v[:, 0] < 0.5) | (v[:, 0] > 1.5)  # two pieces, cut apart in the middle
    seed = int(np.argmin(v[:, 0]))
    mask = roi.flood_fill(edges, allowed, seed)
    np.testing.assert_array_equal(mask, v[:, 0] < 0.5)
    assert not roi.flood_fill(edges, allowed, int(np.argmin(np.abs(v[:, 0] - 1.0)))).any()

"""A geometric criterion for "one leg" of a mesh standing on +y: the piece of the mesh
below the height where that leg joins the rest, as long as it holds no other foot."""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

from nodegraph_morph.geometry.roi import mesh_edges
from nodegraph_morph.types import Mesh


def pieces_below(vertices: np.ndarray, edges: np.ndarray, height: float) -> np.ndarray:
    """Connected-piece label (V,) of the part of the mesh below ``height``; -1 above."""
    below = vertices[:, 1] < height
    e = edges[below[edges[:, 0]] & below[edges[:, 1]]]
    n = len(vertices)
    graph = scipy.sparse.coo_array((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
    return np.where(below, labels, -1)


def leg(mesh: Mesh, toward: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """The leg whose foot lies furthest along ``toward`` (3,).

    Returns (mask of the leg below its top, the top height, the mask of every foot).
    Feet are the pieces below 5% of the height; the leg's top is the highest level
    (in steps of 1% of the height) at which its piece holds no other foot and less
    than 15% of the vertices.
    """
    v = mesh.vertices
    edges = mesh_edges(mesh.faces, len(v))
    low, span = v[:, 1].min(), np.ptp(v[:, 1])
    labels = pieces_below(v, edges, low + 0.05 * span)
    pieces = [np.flatnonzero(labels == i) for i in np.unique(labels[labels >= 0])]
    pieces = [p for p in pieces if len(p) >= 10]
    feet = np.array([p[np.argmin(v[p, 1])] for p in pieces])
    mine = feet[np.argmax(v[feet] @ toward)]
    others = feet[feet != mine]
    found, top = None, None
    for height in low + span * np.arange(0.05, 0.6, 0.01):
        piece = pieces_below(v, edges, height)
        piece = piece == piece[mine]
        if piece[others].any() or piece.sum() > 0.15 * len(v):
            break
        found, top = piece, float(height)
    assert found is not None and top is not None
    every_foot = np.zeros(len(v), dtype=bool)
    every_foot[np.concatenate(pieces)] = True
    return found, top, every_foot

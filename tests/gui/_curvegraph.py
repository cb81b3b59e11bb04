"""A small curve-morph graph for the curve-tool tests: a bumped grid, two groups in a root.

Vertices of the left half (x < 0) get K = 2 curves in group ``left``, the right
half K = 2 curves in group ``right``; both groups are in ``root``; the morph
node ``morph`` shows it. The target lifts every vertex by a smooth bump (+y),
so every curve has a non-zero chord.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nodegraph_morph import Graph, Mesh, write_mesh


def grid(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An n x n grid in the XZ plane over [-1, 1]^2: source, target (bumped up), faces."""
    t = np.linspace(-1.0, 1.0, n)
    x, z = np.meshgrid(t, t, indexing="xy")
    src = np.column_stack([x.ravel(), np.zeros(n * n), z.ravel()])
    dst = src.copy()
    dst[:, 1] = 0.6 + 0.3 * np.cos(1.5 * src[:, 0]) * np.cos(1.5 * src[:, 2])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), \
        idx[1:, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, c, b]), np.column_stack([b, c, d])])
    return src, dst, faces.astype(np.int64)


def build(folder: Path, n: int = 24) -> Graph:
    src, dst, faces = grid(n)
    write_mesh(Mesh(src, faces), folder / "grid_source.ply")
    write_mesh(Mesh(dst, faces), folder / "grid_target.ply")
    left = np.flatnonzero(src[:, 0] < 0.0)
    right = np.flatnonzero(src[:, 0] >= 0.0)
    g = Graph({"frame_start": 1.0, "frame_end": 24.0}, base_dir=folder)
    g.add_node("mesh.MeshFile", name="source", id="source", path="grid_source.ply")
    g.add_node("mesh.MeshFile", name="target", id="target", path="grid_target.ply")
    for name, ids in (("left_curves", left), ("right_curves", right)):
        g.add_node("morph.BaseCurves", name=name, id=name, vertices="indices", indices=ids,
                   intermediate=2, up=(0.0, 0.0, 1.0))
        g.connect("source", "mesh", name, "source")
        g.connect("target", "mesh", name, "target")
    g.add_node("morph.Group", name="left", id="left")
    g.connect("left_curves", "curves", "left", "members")
    g.add_node("morph.Group", name="right", id="right")
    g.connect("right_curves", "curves", "right", "members")
    g.add_node("morph.Group", name="root", id="root")
    g.connect("left", "curves", "root", "members")
    g.connect("right", "curves", "root", "members")
    g.add_node("morph.CurveMorph", name="morph", id="morph")
    g.connect("root", "curves", "morph", "curves")
    g.editor["display"] = "morph"
    return g

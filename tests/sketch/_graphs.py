"""Graph builders and the standard front view of the sketch tests."""

from __future__ import annotations

from typing import Any

import numpy as np

from nodegraph_morph.graph import Graph, Node
from nodegraph_morph.types import Mesh

#: Looking down -z at the origin: world (x, y) -> pixel (400 + 100 x, 300 - 100 y).
FRONT = {"eye": [0.0, 0.0, 10.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
         "projection": "orthographic", "fov": 40.0, "ortho_height": 6.0,
         "width": 800, "height": 600}


def px(xy: Any) -> np.ndarray:
    """World (x, y) points (n, 2) as pixels of :data:`FRONT`."""
    xy = np.asarray(xy, dtype=float)
    return np.column_stack([400.0 + 100.0 * xy[:, 0], 300.0 - 100.0 * xy[:, 1]])


def axis_line(x0: float, x1: float, n: int) -> np.ndarray:
    """n world (x, y) points along the x axis from x0 to x1."""
    return np.column_stack([np.linspace(x0, x1, n), np.zeros(n)])


def sketch_graph(mesh: Mesh, **params: Any) -> tuple[Graph, Node, Node]:
    """An in-memory mesh source feeding one SketchDeform node; returns (graph, source, sketch)."""
    graph = Graph()
    source = graph.add_node("sketchtest.ArrayMesh", name="source", vertices=mesh.vertices,
                            faces=mesh.faces)
    params.setdefault("view", FRONT)
    sketch = graph.add_node("sketch.SketchDeform", name="bend", **params)
    graph.connect(source, "mesh", sketch, "mesh")
    return graph, source, sketch


def quarter_bend(reference: np.ndarray, keep: int = 2) -> np.ndarray:
    """``reference`` (n, 2) along +x with its points from ``keep - 1`` on bent onto a
    quarter circle towards +y, arc length kept; the first ``keep`` points stay."""
    start = reference[keep - 1]
    s = reference[keep - 1:, 0] - start[0]
    radius = s[-1] / (np.pi / 2)
    angle = s / radius
    bent = np.column_stack([start[0] + radius * np.sin(angle),
                            start[1] + radius * (1 - np.cos(angle))])
    return np.vstack([reference[:keep - 1], bent])

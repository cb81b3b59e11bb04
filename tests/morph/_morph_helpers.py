"""Synthetic meshes and small graphs for the morph tests."""

from __future__ import annotations

from typing import Any

import numpy as np

import nodegraph_morph as ngm
from nodegraph_morph.changes import Changes
from nodegraph_morph.node import ComputeContext, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register, unregister
from nodegraph_morph.types import Mesh, Selection


def grid(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """A flat (nx * ny)-vertex grid in the xz plane: vertices (V, 3), faces (F, 3)."""
    x, z = np.meshgrid(np.linspace(0.0, 1.0, nx), np.linspace(0.0, 1.0, ny))
    vertices = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    return vertices, faces


def bent(vertices: np.ndarray, angle: float = 1.0) -> np.ndarray:
    """The grid rotated about the x axis by ``angle`` radians (a hinge at z = 0)."""
    c, s = np.cos(angle), np.sin(angle)
    out = vertices.copy()
    y, z = vertices[:, 1], vertices[:, 2]
    out[:, 1] = c * y - s * z
    out[:, 2] = s * y + c * z
    return out


class ArrayMesh(NodeType):
    """A mesh from array params; reports the rows whose position changed (tests only)."""

    type_name = "morphtest.ArrayMesh"
    outputs = (Output("mesh", Mesh),)
    params = (
        Param("vertices", "array", np.zeros((3, 3)), shape=(None, 3)),
        Param("faces", "array", np.array([[0, 1, 2]]), dtype="i", shape=(None, 3)),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        v, f = ctx.params["vertices"], ctx.params["faces"]
        prev = ctx.previous_params
        if prev is not None and prev["vertices"].shape == v.shape and np.array_equal(
            prev["faces"], f
        ):
            ctx.set_changes("mesh", Changes.from_mask(np.any(prev["vertices"] != v, axis=1)))
        return {"mesh": Mesh(v, f)}


class MaskSelection(NodeType):
    """A selection from a boolean array param (tests only)."""

    type_name = "morphtest.Selection"
    outputs = (Output("selection", Selection),)
    params = (Param("mask", "array", np.zeros(0, bool), dtype="b", shape=(None,)),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        return {"selection": Selection(ctx.params["mask"])}


TEST_TYPES = (ArrayMesh, MaskSelection)


def register_types() -> None:
    """Register the ``morphtest.*`` node types (for the duration of a test module)."""
    for cls in TEST_TYPES:
        register(cls)


def unregister_types() -> None:
    for cls in TEST_TYPES:
        unregister(cls.type_name)


def morph_graph(nx: int = 12, ny: int = 10, frames: tuple[float, float] = (1.0, 25.0)
                ) -> tuple[ngm.Graph, dict[str, Any]]:
    """source grid -> bent target; base curves; CurveMorph. Returns the graph and its nodes."""
    v, f = grid(nx, ny)
    g = ngm.Graph(settings={"frame_start": frames[0], "frame_end": frames[1]})
    src = g.add_node("morphtest.ArrayMesh", name="src", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", name="dst", vertices=bent(v), faces=f)
    base = g.add_node("morph.BaseCurves", name="base", up=(1.0, 0.0, 0.0))
    g.connect(src, "mesh", base, "source")
    g.connect(dst, "mesh", base, "target")
    morph = g.add_node("morph.CurveMorph", name="morph")
    g.connect(base, "curves", morph, "curves")
    return g, {"src": src, "dst": dst, "base": base, "morph": morph, "v": v, "f": f}

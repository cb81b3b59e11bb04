"""Mesh nodes: file input, export, and the plain linear blend of two shapes."""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from nodegraph_morph.changes import Changes
from nodegraph_morph.errors import NodegraphError
from nodegraph_morph.meshio import READ_FORMATS, WRITE_FORMATS, read_mesh, write_mesh
from nodegraph_morph.node import ComputeContext, Input, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register
from nodegraph_morph.types import Mesh


def check_same_topology(a: Mesh, b: Mesh, a_name: str, b_name: str) -> None:
    """Raise ``ValueError`` unless ``a`` and ``b`` have the same vertex count and faces."""
    if a.vertex_count != b.vertex_count:
        raise ValueError(
            f"'{a_name}' has {a.vertex_count} vertices but '{b_name}' has {b.vertex_count}"
        )
    if a.topology_key == b.topology_key:
        return
    if a.face_count != b.face_count:
        raise ValueError(f"'{a_name}' has {a.face_count} faces but '{b_name}' has {b.face_count}")
    differs = np.flatnonzero(np.any(a.faces != b.faces, axis=1))
    i = int(differs[0])
    raise ValueError(
        f"faces differ: face {i} is {a.faces[i].tolist()} in '{a_name}' "
        f"but {b.faces[i].tolist()} in '{b_name}'"
    )


@register
class MeshFile(NodeType):
    """Load a triangle mesh from a file (OBJ, PLY, OFF, STL, GLB), vertex order kept.

    Reloading a file with the same topology reports only the vertices that moved,
    so swapping a base shape recomputes only what differs.
    """

    type_name = "mesh.MeshFile"
    label = "Mesh File"
    outputs = (Output("mesh", Mesh, "the loaded mesh"),)
    params = (
        Param("path", "path", "", "mesh file, relative to the graph file ("
              + ", ".join(READ_FORMATS) + ")"),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        if not ctx.params["path"]:
            raise ValueError("param 'path' is empty: choose a mesh file")
        path = ctx.resolve_path(ctx.params["path"])
        previous: Mesh | None = getattr(self, "mesh", None)
        try:
            mesh = read_mesh(path)
        except NodegraphError as exc:
            raise ValueError(f"param 'path': {exc}") from None
        if previous is not None and previous.topology_key == mesh.topology_key:
            moved = np.any(previous.vertices != mesh.vertices, axis=1)
            ctx.set_changes("mesh", Changes.from_mask(moved))
        self.mesh = mesh
        return {"mesh": mesh}


FRAME_TOKEN = re.compile(r"#+")


def frame_path(template: str, frame: float) -> str:
    """``template`` with a run of ``#`` replaced by the zero-padded frame number."""
    match = FRAME_TOKEN.search(template)
    if match is None:
        return template
    width = len(match.group(0))
    number = f"{round(frame):0{width}d}"
    return template[: match.start()] + number + template[match.end():]


@register
class Export(NodeType):
    """Write the incoming mesh to a file on every evaluation (OBJ, PLY, GLB, NPZ).

    A run of ``#`` in the path becomes the frame number (``out/frame_####.obj``).
    The mesh passes through unchanged.
    """

    type_name = "mesh.Export"
    uses_frame = True
    inputs = (Input("mesh", Mesh, "the mesh to write"),)
    outputs = (Output("mesh", Mesh, "the same mesh, passed through"),)
    params = (
        Param("path", "path", "", "output file, relative to the graph file ("
              + ", ".join(WRITE_FORMATS) + "); '#' runs become the frame number"),
        Param("enabled", "bool", True, "write the file when evaluated"),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        mesh = ctx.input("mesh")
        ctx.set_changes("mesh", ctx.input_changes("mesh"))
        if ctx.params["enabled"]:
            if not ctx.params["path"]:
                raise ValueError("param 'path' is empty: choose an output file")
            path = ctx.resolve_path(frame_path(ctx.params["path"], ctx.frame))
            try:
                write_mesh(mesh, path)
            except NodegraphError as exc:
                raise ValueError(f"param 'path': {exc}") from None
        return {"mesh": mesh}


def frame_weight(frame: float, start: float, end: float) -> float:
    """Normalised time in [0, 1] of ``frame`` in the window [start, end]."""
    if end <= start:
        return 1.0 if frame >= end else 0.0
    return float(min(max((frame - start) / (end - start), 0.0), 1.0))


@register
class LinearMorph(NodeType):
    """Blend two meshes of identical topology in a straight line.

    Each vertex moves ``source + w * (target - source)``. In ``frame`` mode the
    weight ``w`` runs from 0 at the graph's first frame to 1 at its last; in
    ``weight`` mode it is the ``weight`` param. When only some source or target
    vertices change, only those rows are recomputed.
    """

    type_name = "mesh.LinearMorph"
    label = "Linear Morph"
    uses_frame = True
    inputs = (
        Input("source", Mesh, "shape at weight 0"),
        Input("target", Mesh, "shape at weight 1 (same vertex count and faces)"),
    )
    outputs = (Output("mesh", Mesh, "the blended mesh, with the source's faces"),)
    params = (
        Param("mode", "enum", "frame", "where the weight comes from", choices=("frame", "weight")),
        Param("weight", "float", 0.5, "blend weight in 'weight' mode", minimum=0.0, maximum=1.0),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        source: Mesh = ctx.input("source")
        target: Mesh = ctx.input("target")
        check_same_topology(source, target, "source", "target")
        if ctx.params["mode"] == "frame":
            s = ctx.settings
            w = frame_weight(ctx.frame, s.frame_start, s.frame_end)
        else:
            w = ctx.params["weight"]
        out: np.ndarray | None = getattr(self, "out", None)
        rows = ctx.input_changes("source") | ctx.input_changes("target")
        reusable = (
            out is not None
            and w == getattr(self, "w", None)
            and source.topology_key == self.topology
        )
        if reusable and not rows.is_all:
            idx = rows.indices
            _lerp_rows(source.vertices, target.vertices, w, idx, out)
            ctx.set_changes("mesh", rows)
            ctx.report_rows(idx.size)
        else:
            out = np.empty_like(source.vertices)
            np.subtract(target.vertices, source.vertices, out=out)
            out *= w
            out += source.vertices
            if w == 1.0:  # exact target, whatever the rounding of the lerp
                out[:] = target.vertices
            self.out, self.w, self.topology = out, w, source.topology_key
            self.mesh = source.with_vertices(out)
        return {"mesh": self.mesh}


def _lerp_rows(a: np.ndarray, b: np.ndarray, w: float, rows: np.ndarray, out: np.ndarray) -> None:
    """``out[rows] = a[rows] + w * (b[rows] - a[rows])`` (exactly ``b`` when w == 1)."""
    if w == 1.0:
        out[rows] = b[rows]
    else:
        out[rows] = a[rows] + w * (b[rows] - a[rows])

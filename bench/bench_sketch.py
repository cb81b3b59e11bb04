"""Sketch deformer benchmarks on a 100k-vertex tube with a 20k-vertex region of interest.

* ROI + binding: a new reference polyline (seed visibility, cutting planes, flood fill,
  closest-point binding and the first deformation), through the graph;
* per-drag update: one point of the deformed polyline moves, through the graph
  (``set_param`` + ``evaluate``), and the node's compute alone; in screen space and
  in world space;

each against a plain numpy lerp of the ROI vertices (``out[roi] = a[roi] + w (b[roi] -
a[roi])``) measured in the same run. Target: per-drag update under 5 ms.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import nodegraph_morph as ngm
from bench._util import best_ms, report, section
from nodegraph_morph.geometry import roi as roi_math
from nodegraph_morph.node import ComputeContext, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register
from nodegraph_morph.types import Mesh

VIEW = {"eye": [2.5, 0.0, 10.0], "target": [2.5, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
        "projection": "orthographic", "ortho_height": 6.0, "width": 1000, "height": 1000}
PX_PER_UNIT = 1000 / 6.0


@register
class Tube(NodeType):
    """Benchmark-only source: a closed tube of ``rings`` x ``segments`` vertices along +x."""

    type_name = "bench.SketchTube"
    outputs = (Output("mesh", Mesh),)
    params = (Param("rings", "int", 500, minimum=2), Param("segments", "int", 200, minimum=3),
              Param("length", "float", 5.0, minimum=0.1), Param("radius", "float", 0.2))

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        p = ctx.params
        return {"mesh": tube(p["rings"], p["segments"], p["length"], p["radius"])}


def tube(rings: int, segments: int, length: float, radius: float) -> Mesh:
    x = np.linspace(0.0, length, rings)
    a = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([np.repeat(x, segments), np.tile(radius * np.cos(a), rings),
                     np.tile(radius * np.sin(a), rings)], axis=1)
    vertices = np.vstack([ring, [[0.0, 0.0, 0.0], [length, 0.0, 0.0]]])
    r = np.arange(rings - 1)[:, None] * segments
    s = np.arange(segments)[None, :]
    s1 = (s + 1) % segments
    side = np.concatenate([np.stack([r + s, r + segments + s1, r + segments + s], -1),
                           np.stack([r + s, r + s1, r + segments + s1], -1)]).reshape(-1, 3)
    c0, c1, last = rings * segments, rings * segments + 1, (rings - 1) * segments
    caps = np.concatenate([np.stack([np.full(segments, c0), s1[0], s[0]], -1),
                           np.stack([np.full(segments, c1), last + s[0], last + s1[0]], -1)])
    return Mesh(vertices, np.concatenate([side, caps]))


def pixels(xy: np.ndarray) -> np.ndarray:
    """World (x, y) on the tube's axis plane -> pixels of VIEW."""
    return np.column_stack([500.0 + (xy[:, 0] - 2.5) * PX_PER_UNIT,
                            500.0 - xy[:, 1] * PX_PER_UNIT])


def run(quick: bool) -> None:
    rings, segments = (100, 100) if quick else (500, 200)  # 10k or 100k vertices
    graph = ngm.Graph()
    source = graph.add_node("bench.SketchTube", name="tube", rings=rings, segments=segments)
    line = np.column_stack([np.linspace(1.0, 2.0, 7), np.zeros(7)])  # a fifth of the tube
    reference = pixels(line)
    node = graph.add_node("sketch.SketchDeform", name="bend", view=VIEW, reference=reference)
    graph.connect(source, "mesh", node, "mesh")
    mesh = graph.evaluate(node, copy=False)
    roi = np.flatnonzero(mesh.attributes["roi"])
    section(f"sketch: {mesh.vertex_count} vertices, ROI {roi.size} vertices")

    rest = graph.evaluate(source, copy=False).vertices
    target = rest + 0.01
    out = rest.copy()

    def lerp() -> None:
        out[roi] = rest[roi] + 0.5 * (target[roi] - rest[roi])

    lerp_ms = best_ms(lerp, repeat=21)
    report("numpy lerp of the ROI vertices (baseline)", lerp_ms)

    edges_ms = best_ms(lambda: roi_math.face_edges(mesh.faces), repeat=3)
    report("mesh edges for the flood fill (once per topology)", edges_ms, lerp_ms, "lerp")

    shifted = [reference, reference + [0.0, 0.5]]
    state = {"i": 0}

    def rebind() -> None:
        state["i"] ^= 1
        graph.set_param(node, "reference", shifted[state["i"]])
        graph.evaluate(node, copy=False)

    rebind_ms = best_ms(rebind, repeat=3 if quick else 5)
    assert graph.last_stats.rows("bend") == roi.size
    report("ROI + binding (new reference, through the graph)", rebind_ms, lerp_ms, "lerp")

    graph.set_param(node, "reference", reference)
    graph.evaluate(node, copy=False)
    deformed = reference.copy()
    step = {"k": 0}

    def drag() -> None:
        step["k"] += 1
        deformed[4] = reference[4] + [0.0, -2.0 * (step["k"] % 50)]
        graph.set_param(node, "deformed", deformed)
        graph.evaluate(node, copy=False)

    drag_ms = best_ms(drag, repeat=31)
    stats = graph.last_stats.node("bend")
    assert stats is not None and not stats.full and stats.rows == roi.size
    report("per-drag update (set_param + evaluate)", drag_ms, lerp_ms, "lerp", target="< 5 ms")
    computes = []
    for _ in range(31):
        drag()
        computes.append(graph.last_stats.node("bend").ms)
    report("per-drag update (the node's compute alone)", min(computes), lerp_ms, "lerp",
           target="< 5 ms")

    # the same drag in world space: rotation-minimising frames instead of a 2D angle
    world_line = np.column_stack([line, np.zeros(len(line))])
    graph.set_params(node, space="world", reference=world_line, deformed=world_line)
    graph.evaluate(node, copy=False)
    assert graph.last_stats.rows("bend") == roi.size
    moved = world_line.copy()

    def world_drag() -> None:
        step["k"] += 1
        moved[4] = world_line[4] + [0.0, 0.01 * (step["k"] % 50), 0.005 * (step["k"] % 50)]
        graph.set_param(node, "deformed", moved)
        graph.evaluate(node, copy=False)

    world_ms = best_ms(world_drag, repeat=31)
    report("per-drag update, world space (set_param + evaluate)", world_ms, lerp_ms, "lerp",
           target="< 5 ms")


if __name__ == "__main__":
    run(quick=False)

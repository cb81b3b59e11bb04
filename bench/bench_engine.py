"""Engine benchmarks: linear morph per frame, graph file save and load.

* ``mesh.LinearMorph`` evaluated frame after frame through the graph, against a
  bare numpy lerp of the same arrays;
* saving and loading a graph holding a 1M-vertex per-vertex array (target
  under 0.5 s each), against ``np.save``/``np.load`` of the same array.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

import nodegraph_morph as ngm
from bench._util import best_ms, report, section
from nodegraph_morph.node import ComputeContext, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register
from nodegraph_morph.types import Mesh


@register
class RandomMesh(NodeType):
    """Benchmark-only source: ``count`` random vertices, a few faces."""

    type_name = "bench.RandomMesh"
    outputs = (Output("mesh", Mesh),)
    params = (Param("count", "int", 1000, minimum=3), Param("seed", "int", 0))

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        rng = np.random.default_rng(ctx.params["seed"])
        v = rng.normal(size=(ctx.params["count"], 3))
        f = np.arange(ctx.params["count"] // 3 * 3).reshape(-1, 3)
        return {"mesh": Mesh(v, f)}


@register
class PerVertexArray(NodeType):
    """Benchmark-only holder of a per-vertex float array param (like a painted map)."""

    type_name = "bench.PerVertexArray"
    outputs = (Output("value", float),)
    params = (Param("values", "array", np.zeros(0), dtype="f", shape=(None,)),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        return {"value": float(ctx.params["values"].sum())}


def linear_morph_graph(count: int) -> ngm.Graph:
    g = ngm.Graph(settings={"frame_start": 0, "frame_end": 1000})
    a = g.add_node("bench.RandomMesh", name="a", count=count, seed=1)
    b = g.add_node("bench.RandomMesh", name="b", count=count, seed=2)
    m = g.add_node("mesh.LinearMorph", name="morph")
    g.connect(a, "mesh", m, "source")
    g.connect(b, "mesh", m, "target")
    return g


def bench_linear_morph(count: int) -> None:
    g = linear_morph_graph(count)
    g.evaluate("morph", frame=0, copy=False)
    frames = iter(range(1, 10**6))

    def step() -> None:
        g.evaluate("morph", frame=next(frames), copy=False)

    a = g.evaluate("a", copy=False).vertices
    b = g.evaluate("b", copy=False).vertices
    weights = iter(np.linspace(0, 1, 10**6))

    def lerp() -> None:
        w = next(weights)
        _ = a + w * (b - a)

    base = best_ms(lerp, repeat=9)
    ms = best_ms(step, repeat=9)
    report(f"LinearMorph frame step, {count:,} vertices", ms, base, "numpy lerp")


def bench_graph_file(count: int) -> None:
    values = np.random.default_rng(0).normal(size=count)
    g = ngm.Graph()
    g.add_node("bench.PerVertexArray", name="painted", values=values)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "g.json"

        def save() -> None:
            ngm.save(g, path)

        def load() -> None:
            ngm.load(path)

        def np_roundtrip_save() -> None:
            buf = io.BytesIO()
            np.save(buf, values)

        save_ms = best_ms(save, repeat=5)
        load_ms = best_ms(load, repeat=5)
        base = best_ms(np_roundtrip_save, repeat=5)
        size = path.stat().st_size / 1e6
    report(f"save graph with a {count:,}-vertex float array ({size:.1f} MB)", save_ms, base,
           "np.save to memory", target="< 500 ms")
    report(f"load graph with a {count:,}-vertex float array", load_ms, base,
           "np.save to memory", target="< 500 ms")


def run(quick: bool) -> None:
    section("engine")
    for count in (100_000,) if quick else (100_000, 1_000_000):
        bench_linear_morph(count)
    bench_graph_file(100_000 if quick else 1_000_000)

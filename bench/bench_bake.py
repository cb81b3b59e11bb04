"""Bake benchmark: 240 frames of a 100k-vertex curve morph to a point cache and to USD.

The morph is ``morph.BaseCurves`` (every vertex, K = 2, Catmull-Rom) ->
``morph.CurveMorph`` (constant speed) with a ``morph.TimingMap`` gradient (each
vertex travels for half the range, the windows sweeping across the mesh), on a
generated 317 x 317 vertex sheet (100 489 vertices) morphing into a wave. The
graph and its two meshes are written to a temporary directory and baked from
the file, as the CLI does. The meshes are binary PLY, which every worker reads
once (the bench also prints what reading the same mesh as OBJ text costs). The bakes:

* ``serial``: this process, frame after frame (incremental);
* ``--workers 2``: two worker processes, a contiguous frame range each;
* Dask: a LocalCluster of two worker processes already running, as a farm
  (the job, with the meshes as bytes, is sent to the workers, the points come
  back over TCP) and with ``--shared-fs`` (workers read the meshes and leave
  their points in files beside the output); and ``--dask`` (a LocalCluster
  started by the bake: its start-up is included).

The point cache and USD are written by one process from every frame's points,
so once evaluation is cheap they are bound by that writer and by moving the
points between processes. For contrast the bench also bakes an OBJ sequence,
whose per-frame encoding runs in the workers.

Each figure is frames per second and its ratio to the serial bake of the same
output, measured in the same run (one run each: a bake is long). The serial
bake of the point cache is also compared with plain numpy: the same frames
evaluated into a list, stacked and written with ``np.save`` (no bake machinery).
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import nodegraph_morph as ngm
from bench._util import section


def _sheet(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An n x n vertex sheet (z = 0) and its wave-shaped target; vertices (n*n, 3), faces."""
    u, v = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n), indexing="ij")
    flat = np.column_stack([u.ravel(), v.ravel(), np.zeros(n * n)])
    wave = flat.copy()
    wave[:, 2] = 0.15 * np.sin(6.0 * np.pi * flat[:, 0]) * np.cos(4.0 * np.pi * flat[:, 1])
    wave[:, :2] = 0.5 + (flat[:, :2] - 0.5) * 0.8
    quads = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    faces = np.concatenate([np.column_stack([quads, quads + n, quads + 1]),
                            np.column_stack([quads + 1, quads + n, quads + n + 1])])
    return flat, wave, faces


def build_graph(directory: Path, side: int, frames: int) -> Path:
    """Write the two meshes and the curve-morph graph into ``directory``; return the graph."""
    flat, wave, faces = _sheet(side)
    ngm.write_mesh(ngm.Mesh(flat, faces), directory / "sheet.ply")
    ngm.write_mesh(ngm.Mesh(wave, faces), directory / "wave.ply")
    g = ngm.Graph({"frame_start": 1, "frame_end": frames, "fps": 24, "output": "morph"},
                  base_dir=directory)
    src = g.add_node("mesh.MeshFile", name="sheet", path="sheet.ply")
    dst = g.add_node("mesh.MeshFile", name="wave", path="wave.ply")
    curves = g.add_node("morph.BaseCurves", name="curves", intermediate=2,
                        profile=[[0.0, 0.0, 0.3], [0.0, 0.0, 0.3]])
    timing = g.add_node("morph.TimingMap", name="timing", source="gradient", axis=(1, 0, 0))
    morph = g.add_node("morph.CurveMorph", name="morph", id="morph", speed="constant")
    g.connect(src, "mesh", curves, "source")
    g.connect(dst, "mesh", curves, "target")
    g.connect(src, "mesh", timing, "mesh")
    g.connect(curves, "curves", morph, "curves")
    g.connect(timing, "timing", morph, "timing")
    path = directory / "bench_bake.json"
    ngm.save(g, path)
    return path


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _line(label: str, frames: int, seconds: float, serial: float | None) -> None:
    fps = frames / seconds
    text = f"{label:<52s} {seconds:8.2f} s {fps:8.1f} frames/s"
    if serial is not None:
        text += f"   x{serial / seconds:5.2f} of serial (speed-up)"
    print(text, flush=True)


def run(quick: bool) -> None:
    import distributed

    side, frames = (100, 24) if quick else (317, 240)
    outputs = (("npz point cache", "npz"), ("USD (.usdc)", "usdc"))
    with tempfile.TemporaryDirectory(prefix="bench-bake-") as tmp:
        root = Path(tmp)
        graph = build_graph(root, side, frames)
        section(f"bake {frames} frames of a {side * side}-vertex morph.CurveMorph "
                f"({os.cpu_count()} cores, shared with other users: figures are noisy)")
        span = f"1:{frames}"
        ngm.bake(graph, "1:2", root / "warm.npz")  # compiled kernels loaded, files cached
        sheet = ngm.read_mesh(root / "sheet.ply")
        ngm.write_mesh(sheet, root / "sheet.obj")
        obj_s = _timed(lambda: ngm.read_mesh(root / "sheet.obj"))
        ply_s = _timed(lambda: ngm.read_mesh(root / "sheet.ply"))
        print(f"{'reading one input mesh (once per worker)':<52s} PLY {ply_s:.3f} s, "
              f"OBJ {obj_s:.3f} s", flush=True)

        # plain numpy: evaluate every frame into a list, stack it, np.save it
        g = ngm.load(graph)
        t0 = time.perf_counter()
        points = np.stack([g.evaluate("morph", frame=f, copy=False).vertices
                           for f in range(1, frames + 1)])
        np.save(root / "floor.npy", points)
        floor = time.perf_counter() - t0
        del points, g
        _line("plain numpy: evaluate, np.stack, np.save (T, V, 3)", frames, floor, None)

        # Processes first: this process still has one thread, so workers are forked
        # (as from the CLI); a Dask client leaves threads behind.
        serial: dict[str, float] = {}
        for name, ext in outputs:
            print(f"-- {name}", flush=True)
            serial[ext] = _timed(lambda ext=ext: ngm.bake(graph, span, root / f"s.{ext}"))
            _line("serial", frames, serial[ext], serial[ext])
            if ext == "npz":
                print(f"{'  (serial bake vs plain numpy)':<52s} x{serial[ext] / floor:5.2f} "
                      "of its time", flush=True)
            seconds = _timed(lambda ext=ext: ngm.bake(graph, span, root / f"w.{ext}",
                                                      workers=2))
            _line("--workers 2", frames, seconds, serial[ext])

        # Where the work is per frame, not in one writer: an OBJ sequence (text encoding).
        seq_frames = max(2, frames // 5)
        print(f"-- OBJ sequence, {seq_frames} frames (encoding runs in the workers)",
              flush=True)
        seq_span = f"1:{seq_frames}"
        serial_seq = _timed(lambda: ngm.bake(graph, seq_span, root / "seq_s"))
        _line("serial", seq_frames, serial_seq, serial_seq)
        seconds = _timed(lambda: ngm.bake(graph, seq_span, root / "seq_w", workers=2))
        _line("--workers 2", seq_frames, seconds, serial_seq)

        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=":0",
                                      silence_logs=logging.ERROR) as cluster, \
                distributed.Client(cluster) as client:
            ngm.bake(graph, "1:2", root / "warm.npz", scheduler=client)  # workers imported
            for name, ext in outputs:
                print(f"-- {name} on Dask", flush=True)
                seconds = _timed(lambda ext=ext: ngm.bake(graph, span, root / f"d.{ext}",
                                                          scheduler=client))
                _line("LocalCluster x2: meshes shipped, points returned", frames, seconds,
                      serial[ext])
                seconds = _timed(lambda ext=ext: ngm.bake(graph, span, root / f"f.{ext}",
                                                          scheduler=client, shared_fs=True))
                _line("LocalCluster x2: --shared-fs", frames, seconds, serial[ext])
        print("-- --dask (LocalCluster started by the bake, workers cold)", flush=True)
        seconds = _timed(lambda: ngm.bake(graph, span, root / "l.npz", scheduler="local",
                                          workers=2))
        _line("--dask --workers 2, npz, start-up included", frames, seconds, serial["npz"])
        pairs = [(f"s.{ext}", f"{k}.{ext}") for _, ext in outputs for k in ("w", "d", "f")]
        pairs.append(("s.npz", "l.npz"))
        differ = [b for a, b in pairs if (root / a).read_bytes() != (root / b).read_bytes()]
        print(f"every parallel output identical to the serial bake: {not differ}"
              + (f" (differ: {', '.join(differ)})" if differ else ""), flush=True)

"""Baking: evaluate a graph over a range of frames and write the meshes.

:func:`bake` evaluates frames in order, incrementally (each frame recomputes
only what changed since the previous one), and writes one file per frame into
a directory. Every file is written atomically.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from nodegraph_morph.errors import NodegraphError
from nodegraph_morph.graph import Graph, NodeRef
from nodegraph_morph.meshio import write_mesh
from nodegraph_morph.types import Mesh

__all__ = ["SEQUENCE_FORMATS", "FrameRange", "bake", "frame_file_name", "parse_frames"]

SEQUENCE_FORMATS = ("obj", "ply", "npz")

ProgressCallback = Callable[[int, int, float], None]
"""``progress(done, total, frame)`` is called after each frame is written."""


@dataclass(frozen=True)
class FrameRange:
    """Frames ``start, start + step, ...`` up to and including ``end``."""

    start: float
    end: float
    step: float = 1.0

    def frames(self) -> list[float]:
        count = math.floor((self.end - self.start) / self.step + 1e-9) + 1
        return [self.start + i * self.step for i in range(count)]


def parse_frames(spec: str) -> FrameRange:
    """Parse ``START:END[:STEP]`` (inclusive end); ``ValueError`` with the reason."""
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise ValueError(f"frames must be START:END or START:END:STEP, got {spec!r}")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"frames must be numbers, got {spec!r}") from None
    if not all(math.isfinite(x) for x in numbers):
        raise ValueError(f"frames must be finite, got {spec!r}")
    start, end = numbers[0], numbers[1]
    step = numbers[2] if len(numbers) == 3 else 1.0
    if step <= 0:
        raise ValueError(f"the frame step must be positive, got {step:g}")
    if end < start:
        raise ValueError(f"the end frame {end:g} is before the start frame {start:g}")
    return FrameRange(start, end, step)


def frame_file_name(stem: str, frame: float, ext: str) -> str:
    """``stem.0012.ext`` for whole frames, ``stem.0012.500.ext`` for sub-frames."""
    if float(frame).is_integer():
        return f"{stem}.{int(frame):04d}.{ext}"
    whole = math.floor(frame)
    frac = round((frame - whole) * 1000)
    return f"{stem}.{whole:04d}.{frac:03d}.{ext}"


def evaluate_frames(graph: Graph, node: NodeRef, frames: Sequence[float]):
    """Yield ``(frame, mesh)`` for each frame; the mesh is valid until the next one."""
    for frame in frames:
        mesh = graph.evaluate(node, frame=frame, copy=False)
        if not isinstance(mesh, Mesh):
            raise NodegraphError(
                f"node '{graph.node(node).name}' does not output a mesh; bake needs one"
            )
        yield frame, mesh


def bake(
    graph: Graph,
    frames: FrameRange | Sequence[float],
    out: str | os.PathLike[str],
    *,
    node: NodeRef | None = None,
    format: str = "obj",
    stem: str | None = None,
    progress: ProgressCallback | None = None,
) -> list[Path]:
    """Evaluate ``node`` at every frame and write one mesh file per frame into ``out``.

    Args:
        graph: the graph to evaluate.
        frames: a :class:`FrameRange` or explicit frame numbers.
        out: output directory (created if missing).
        node: node to evaluate (default: the graph's default output).
        format: ``obj``, ``ply`` or ``npz``.
        stem: file-name stem (default: the node's name).
        progress: called as ``progress(done, total, frame)``.

    Returns:
        The written paths, in frame order.
    """
    if format not in SEQUENCE_FORMATS:
        known = ", ".join(SEQUENCE_FORMATS)
        raise NodegraphError(f"unknown bake format '{format}' (known: {known})")
    frame_list = frames.frames() if isinstance(frames, FrameRange) else [float(f) for f in frames]
    if not frame_list:
        raise NodegraphError("no frames to bake")
    target = graph.default_output() if node is None else graph.node(node)
    out_dir = Path(out)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise NodegraphError(f"cannot create output directory {out_dir}: {exc.strerror}") from None
    name = stem or target.name
    written = []
    total = len(frame_list)
    for done, (frame, mesh) in enumerate(evaluate_frames(graph, target, frame_list), start=1):
        path = out_dir / frame_file_name(name, frame, format)
        write_mesh(mesh, path)
        written.append(path)
        if progress is not None:
            progress(done, total, frame)
    return written

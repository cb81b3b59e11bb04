"""Generated test shapes for the sketch deformer: capped cylinders along +x."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodegraph_morph.types import Mesh


@dataclass(frozen=True)
class Cylinder:
    """A closed triangulated cylinder along +x and where its vertices came from.

    Attributes:
        mesh: the mesh; ring vertices first (ring after ring), then the two cap centres.
        ring: (V,) ring index of each vertex (-1 for the cap centres).
        x: (rings,) x of each ring.
        radius: the radius.
    """

    mesh: Mesh
    ring: np.ndarray
    x: np.ndarray
    radius: float

    def ring_rows(self, i: int) -> np.ndarray:
        return np.flatnonzero(self.ring == i)

    @property
    def mean_edge_length(self) -> float:
        f = self.mesh.faces
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        v = self.mesh.vertices
        return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())


def cylinder(radius: float = 0.2, x0: float = -1.0, x1: float = 4.0, rings: int = 101,
             segments: int = 32) -> Cylinder:
    """A capped cylinder of ``radius`` from ``x0`` to ``x1``, ``rings`` rings of ``segments``."""
    x = np.linspace(x0, x1, rings)
    a = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring_pts = np.stack(
        [np.repeat(x, segments), np.tile(radius * np.cos(a), rings),
         np.tile(radius * np.sin(a), rings)], axis=1)
    caps = np.array([[x0, 0.0, 0.0], [x1, 0.0, 0.0]])
    vertices = np.vstack([ring_pts, caps])
    r = np.arange(rings - 1)[:, None] * segments
    s = np.arange(segments)[None, :]
    s1 = (s + 1) % segments
    a0, a1, b0, b1 = r + s, r + s1, r + segments + s, r + segments + s1
    side = np.concatenate([np.stack([a0, b1, b0], -1).reshape(-1, 3),
                           np.stack([a0, a1, b1], -1).reshape(-1, 3)])
    c0, c1 = rings * segments, rings * segments + 1
    last = (rings - 1) * segments
    cap0 = np.stack([np.full(segments, c0), s1[0], s[0]], -1)
    cap1 = np.stack([np.full(segments, c1), last + s[0], last + s1[0]], -1)
    faces = np.concatenate([side, cap0, cap1]).astype(np.int64)
    ring = np.concatenate([np.repeat(np.arange(rings), segments), [-1, -1]])
    return Cylinder(Mesh(vertices, faces), ring, x, radius)

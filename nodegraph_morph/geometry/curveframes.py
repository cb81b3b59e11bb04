"""Rotation-minimising frames along one curve, and the "space" map between two curves.

A group in *space* mode expresses member points in the frames of its control
curve: a point ``P`` at curve parameter ``u`` has local coordinates
``F(u) (P - C(u))`` in the rest curve's frame ``F`` (rows: tangent, normal,
binormal) and is placed at ``C'(u) + F'(u)^T`` (those coordinates) on the edited
curve. :func:`space_map` returns, per parameter, ``A = F'^T F``, ``C(u)`` and
``C'(u)``, so that ``P' = P + (C' - C) + (A - I)(P - C)``.

Frames are rotation-minimising (double reflection, Wang et al. 2008) on a dense
sampling of the curve, started from the reference direction ``up`` made
perpendicular to the first tangent. Where the tangent vanishes (coincident
control points) the previous frame is kept; a curve whose tangent vanishes
everywhere gets the world frame, so degenerate groups never produce NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nodegraph_morph.geometry import splines

FloatArray = NDArray[np.float64]

SAMPLES_PER_SEGMENT = 32
"""Frame propagation steps per curve segment."""

__all__ = ["SAMPLES_PER_SEGMENT", "rotation_minimising_frames", "space_map"]


def _unit(v: FloatArray, eps: float) -> FloatArray | None:
    n = float(np.sqrt(v @ v))
    return None if n <= eps else v / n


def rotation_minimising_frames(
    positions: ArrayLike, tangents: ArrayLike, up: ArrayLike = (0.0, 1.0, 0.0)
) -> FloatArray:
    """Frames (S, 3, 3), rows (tangent, normal, binormal), along sampled points (S, 3).

    ``tangents`` (S, 3) need not be unit length. ``up`` fixes the first normal.
    """
    x = np.asarray(positions, dtype=np.float64)
    t = np.asarray(tangents, dtype=np.float64)
    count = x.shape[0]
    scale = max(float(np.abs(t).max(initial=0.0)), 1e-300)
    eps = 1e-12 * scale
    frames = np.empty((count, 3, 3))
    start = next((i for i in range(count) if _unit(t[i], eps) is not None), None)
    if start is None:
        frames[:] = np.eye(3)
        return frames
    tangent = _unit(t[start], eps)
    reference = np.asarray(up, dtype=np.float64)
    normal = reference - (reference @ tangent) * tangent
    if _unit(normal, 1e-6 * float(np.sqrt(reference @ reference))) is None:
        axis = np.eye(3)[int(np.argmin(np.abs(tangent)))]
        normal = axis - (axis @ tangent) * tangent
    normal = normal / np.sqrt(normal @ normal)
    for i in range(count):
        if i > start:
            next_tangent = _unit(t[i], eps)
            if next_tangent is not None:
                v1 = x[i] - x[i - 1]
                c1 = float(v1 @ v1)
                if c1 > 0.0:
                    r_l = normal - (2.0 / c1) * (v1 @ normal) * v1
                    t_l = tangent - (2.0 / c1) * (v1 @ tangent) * v1
                else:
                    r_l, t_l = normal, tangent
                v2 = next_tangent - t_l
                c2 = float(v2 @ v2)
                normal = r_l - (2.0 / c2) * (v2 @ r_l) * v2 if c2 > 0.0 else r_l
                normal = normal - (normal @ next_tangent) * next_tangent
                normal = normal / np.sqrt(normal @ normal)
                tangent = next_tangent
        frames[i, 0] = tangent
        frames[i, 1] = normal
        frames[i, 2] = np.cross(tangent, normal)
    return frames


def _frames_at(points: FloatArray, u: FloatArray, kind: str, shape: dict[str, Any],
               up: ArrayLike) -> tuple[FloatArray, FloatArray]:
    segments = max(points.shape[0] - 1, 1)
    dense = np.linspace(0.0, 1.0, SAMPLES_PER_SEGMENT * segments + 1)
    grid, inverse = np.unique(np.concatenate([dense, u]), return_inverse=True)
    where = inverse[dense.size:]
    positions = splines.evaluate(points, grid, kind, **shape)
    tangents = splines.derivative(points, grid, kind, **shape)
    frames = rotation_minimising_frames(positions, tangents, up)
    return frames[where], positions[where]


def space_map(
    rest: ArrayLike,
    edited: ArrayLike,
    u: ArrayLike,
    kind: str = "catmull-rom",
    shape: dict[str, Any] | None = None,
    up: ArrayLike = (0.0, 1.0, 0.0),
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(A, C, C')`` at parameters ``u`` (J,) for a rest and an edited control curve (n, 3).

    ``A`` (J, 3, 3) = ``F'^T F``, ``C``, ``C'`` (J, 3) the curve points; see the
    module docstring for how a point follows.
    """
    shape = dict(shape or {})
    params = np.asarray(u, dtype=np.float64)
    f_rest, c_rest = _frames_at(np.asarray(rest, np.float64), params, kind, shape, up)
    f_edit, c_edit = _frames_at(np.asarray(edited, np.float64), params, kind, shape, up)
    a = np.einsum("jkx,jky->jxy", f_edit, f_rest)
    return a, c_rest, c_edit

"""Helpers shared by the geometry tests (conftest puts this folder on sys.path)."""

from __future__ import annotations

import numpy as np

INTERPOLATING_KINDS = ("linear", "catmull-rom", "cardinal", "kochanek-bartels")
ALL_KINDS = (*INTERPOLATING_KINDS, "bspline")

# Shape keywords that exercise every code path of each kind.
SHAPES: dict[str, list[dict[str, object]]] = {
    "linear": [{}],
    "catmull-rom": [{}, {"alpha": 0.5}, {"alpha": 1.0, "end": "phantom"}],
    "cardinal": [{"tension": 0.4}, {"tension": -0.3, "alpha": 0.5, "end": "phantom"}],
    "kochanek-bartels": [
        {"tension": 0.2, "continuity": 0.0, "bias": -0.4},
        {"tension": -0.1, "continuity": 0.6, "bias": 0.3, "alpha": 0.5},
        {"tension": 0.3, "continuity": -0.5, "bias": 0.5, "end": ("phantom", "natural")},
    ],
    "bspline": [{}],
}


def kind_shapes(kinds: tuple[str, ...] = ALL_KINDS) -> list[tuple[str, dict[str, object]]]:
    """(kind, shape keywords) pairs for parametrised tests."""
    return [(kind, shape) for kind in kinds for shape in SHAPES[kind]]


def shape_id(value: object) -> str:
    if isinstance(value, dict):
        return ",".join(f"{k}={v}" for k, v in value.items()) or "default"
    return str(value)


def gentle_curves(rng: np.random.Generator, n_curves: int, n_points: int, dim: int = 3,
                  bend: float = 0.15) -> np.ndarray:
    """Control polygons that advance steadily with a little random bending."""
    step = np.zeros(dim)
    step[0] = 1.0
    return np.cumsum(step + bend * rng.standard_normal((n_curves, n_points, dim)), axis=1)


def polyline_length(points: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(points, axis=-2), axis=-1).sum(axis=-1)

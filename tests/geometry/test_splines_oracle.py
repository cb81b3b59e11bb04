"""Comparison with an independent implementation, the ``splines`` package (PyPI).

Conventions to map: ``splines`` parameterises by the knot values ``t`` (the
grid: 0, 1, 2, ... for uniform, cumulative ``|chord| ** alpha`` otherwise),
while our global ``u`` is uniform per segment; its default end condition is
"natural" (ours too); TCB values are given for interior vertices only.
Phantom ends are checked by giving ``splines`` the reflected phantom points
explicitly and comparing the segments between the real points.
"""

from __future__ import annotations

import numpy as np
import pytest

from nodegraph_morph.geometry import splines as spl

oracle = pytest.importorskip("splines")


def _oracle_parameters(curve: object, n_segments: int, u: np.ndarray) -> np.ndarray:
    """Map our global u to the oracle's knot parameter t (same segment, same local s)."""
    grid = np.asarray(curve.grid, dtype=float)
    x = u * n_segments
    index = np.minimum(np.floor(x).astype(int), n_segments - 1)
    local = x - index
    return grid[index] + local * (grid[index + 1] - grid[index])


def _local_derivative_scale(curve: object, n_segments: int, u: np.ndarray) -> np.ndarray:
    """du -> dt: dp/du = dp/dt * dt/du, dt/du = n_segments * (t[i+1] - t[i])."""
    grid = np.asarray(curve.grid, dtype=float)
    index = np.minimum(np.floor(u * n_segments).astype(int), n_segments - 1)
    return n_segments * (grid[index + 1] - grid[index])


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_catmull_rom_matches_oracle(backend, rng, alpha):
    u = np.linspace(0.0, 1.0, 97)
    for _ in range(5):
        points = rng.standard_normal((6, 3))
        reference = oracle.CatmullRom(points, alpha=alpha or None)
        t = _oracle_parameters(reference, 5, u)
        np.testing.assert_allclose(
            spl.evaluate(points, u, "catmull-rom", alpha=alpha), reference.evaluate(t), atol=1e-13
        )
        scale = _local_derivative_scale(reference, 5, u)[:, None]
        np.testing.assert_allclose(
            spl.derivative(points, u, "catmull-rom", alpha=alpha),
            reference.evaluate(t, 1) * scale,
            atol=1e-12,
        )


@pytest.mark.parametrize("alpha", [0.0, 0.5])
def test_kochanek_bartels_matches_oracle(backend, rng, alpha):
    u = np.linspace(0.0, 1.0, 121)
    for _ in range(5):
        points = rng.standard_normal((7, 2))
        tcb = rng.uniform(-0.8, 0.8, (5, 3))
        reference = oracle.KochanekBartels(points, tcb=tcb, alpha=alpha or None)
        per_knot = np.vstack([np.zeros(3), tcb, np.zeros(3)])
        ours = spl.evaluate(points, u, "kochanek-bartels", alpha=alpha, tension=per_knot[:, 0],
                          continuity=per_knot[:, 1], bias=per_knot[:, 2])
        t = _oracle_parameters(reference, 6, u)
        np.testing.assert_allclose(ours, reference.evaluate(t), atol=1e-13)


def test_cardinal_is_kochanek_bartels_tension_in_oracle(backend, rng):
    points = rng.standard_normal((6, 3))
    u = np.linspace(0.0, 1.0, 61)
    for tension in (-0.4, 0.25, 0.9):
        reference = oracle.KochanekBartels(points, tcb=(tension, 0.0, 0.0))
        ours = spl.evaluate(points, u, "cardinal", tension=np.r_[0.0, [tension] * 4, 0.0])
        np.testing.assert_allclose(ours, reference.evaluate(u * 5), atol=1e-13)


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_phantom_ends_match_oracle_with_explicit_phantom_points(backend, rng, alpha):
    u = np.linspace(0.0, 1.0, 81)
    for _ in range(4):
        points = rng.standard_normal((5, 3))
        tension, continuity, bias = rng.uniform(-0.6, 0.6, 3)
        padded = np.vstack([2 * points[0] - points[1], points, 2 * points[-1] - points[-2]])
        reference = oracle.KochanekBartels(padded, tcb=(tension, continuity, bias),
                                           alpha=alpha or None)
        ours = spl.evaluate(points, u, "kochanek-bartels", tension=tension, continuity=continuity,
                          bias=bias, alpha=alpha, end="phantom")
        grid = np.asarray(reference.grid, dtype=float)
        x = u * 4
        index = np.minimum(np.floor(x).astype(int), 3)
        t = grid[index + 1] + (x - index) * (grid[index + 2] - grid[index + 1])
        np.testing.assert_allclose(ours, reference.evaluate(t), atol=1e-12)

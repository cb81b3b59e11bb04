"""Engine-test fixtures: the ``testing.*`` node types and small meshes."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

import _testnodes

# Registered at import: some test modules build sample graphs at collection time.
_testnodes.register_all()


@pytest.fixture(autouse=True, scope="session")
def testing_node_types():
    """The ``testing.*`` node types, removed again when the session ends."""
    yield
    _testnodes.unregister_all()


def grid_mesh(n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """An n x n vertex grid in the z = 0 plane: vertices (n*n, 3), faces (2(n-1)^2, 3)."""
    ij = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    vertices = np.column_stack([ij.astype(float), np.zeros(n * n)])
    quads = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    faces = np.concatenate(
        [np.column_stack([quads, quads + n, quads + 1]),
         np.column_stack([quads + 1, quads + n, quads + n + 1])]
    )
    return vertices, faces

"""Shared fixtures: paths to the shipped meshes and example graphs."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO / "data" / "meshes"
GRAPHS = REPO / "graphs"


@pytest.fixture
def meshes_dir() -> Path:
    """Directory of the meshes shipped with the repository (see its README)."""
    return MESHES


@pytest.fixture
def graphs_dir() -> Path:
    """Directory of the example graphs."""
    return GRAPHS

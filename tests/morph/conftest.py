"""Morph-test fixtures: in-memory mesh and selection nodes (``morphtest.*``), small graphs."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import _morph_helpers


@pytest.fixture(autouse=True, scope="module")
def morphtest_node_types():
    """The ``morphtest.*`` node types, registered only while a morph test module runs."""
    _morph_helpers.register_types()
    yield
    _morph_helpers.unregister_types()

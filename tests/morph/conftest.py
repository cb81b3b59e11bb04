"""Morph-test fixtures: in-memory mesh and selection nodes (``morphtest.*``), small graphs."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import _morph_helpers  # noqa: F401  (registers the morphtest.* node types)

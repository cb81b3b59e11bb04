"""Fixtures of the sketch tests: an in-memory mesh source node and graph builders."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from nodegraph_morph.changes import Changes
from nodegraph_morph.node import ComputeContext, Input, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register, unregister
from nodegraph_morph.types import Mesh, Selection

sys.path.insert(0, str(Path(__file__).parent))


class ArrayMesh(NodeType):
    """A mesh from array params; reports the rows whose position changed."""

    type_name = "sketchtest.ArrayMesh"
    outputs = (Output("mesh", Mesh),)
    params = (
        Param("vertices", "array", np.zeros((3, 3)), dtype="f", shape=(None, 3)),
        Param("faces", "array", np.array([[0, 1, 2]]), dtype="i", shape=(None, 3)),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        v, f = ctx.params["vertices"], ctx.params["faces"]
        prev = ctx.previous_params
        if prev is not None and prev["vertices"].shape == v.shape and np.array_equal(
            prev["faces"], f
        ):
            ctx.set_changes("mesh", Changes.from_mask(np.any(prev["vertices"] != v, axis=1)))
        return {"mesh": Mesh(v, f)}


class MaskSelection(NodeType):
    """A Selection from a bool array param."""

    type_name = "sketchtest.MaskSelection"
    outputs = (Output("selection", Selection),)
    params = (Param("mask", "array", np.zeros(1, dtype=bool), dtype="b", shape=(None,)),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        return {"selection": Selection(ctx.params["mask"])}


class Recorder(NodeType):
    """Passes a mesh through and records the input changes of every compute."""

    type_name = "sketchtest.Recorder"
    inputs = (Input("mesh", Mesh),)
    outputs = (Output("mesh", Mesh),)
    seen: ClassVar[list[Changes]] = []

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        changes = ctx.input_changes("mesh")
        Recorder.seen.append(changes)
        ctx.set_changes("mesh", changes)
        return {"mesh": ctx.input("mesh")}


TEST_TYPES = (ArrayMesh, MaskSelection, Recorder)
for _cls in TEST_TYPES:
    register(_cls)


@pytest.fixture(autouse=True, scope="session")
def sketch_test_node_types():
    """The ``sketchtest.*`` node types, removed again when the session ends."""
    yield
    for cls in TEST_TYPES:
        unregister(cls.type_name)


@pytest.fixture
def recorded() -> list[Changes]:
    """The input changes seen by ``sketchtest.Recorder`` nodes during the test."""
    Recorder.seen.clear()
    return Recorder.seen

"""Small node types used only by the engine tests (registered under ``testing.*``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from nodegraph_morph.changes import Changes
from nodegraph_morph.node import ComputeContext, Input, NodeType, Output
from nodegraph_morph.params import Param
from nodegraph_morph.registry import register, unregister
from nodegraph_morph.types import Mesh


class ArrayMesh(NodeType):
    """A mesh from array params; reports the rows whose position changed."""

    type_name = "testing.ArrayMesh"
    outputs = (Output("mesh", Mesh),)
    params = (
        Param("vertices", "array", np.zeros((3, 3)), dtype="f", shape=(None, 3)),
        Param("faces", "array", np.array([[0, 1, 2]]), dtype="i", shape=(None, 3)),
    )

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        v, f = ctx.params["vertices"], ctx.params["faces"]
        prev = ctx.previous_params
        same_topology = prev is not None and prev["vertices"].shape == v.shape and (
            prev["faces"].shape == f.shape and np.array_equal(prev["faces"], f)
        )
        if same_topology:
            ctx.set_changes("mesh", Changes.from_mask(np.any(prev["vertices"] != v, axis=1)))
        return {"mesh": Mesh(v, f)}


class Number(NodeType):
    """A float constant."""

    type_name = "testing.Number"
    outputs = (Output("value", float),)
    params = (Param("value", "float", 1.0, "the number", minimum=-100.0, maximum=100.0),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        return {"value": ctx.params["value"]}


class Sum(NodeType):
    """Sum of any number of floats, plus an optional extra one."""

    type_name = "testing.Sum"
    inputs = (Input("terms", float, multi=True), Input("extra", float, optional=True))
    outputs = (Output("value", float),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        extra = ctx.input("extra")
        return {"value": float(sum(ctx.input("terms")) + (extra or 0.0))}


class FrameValue(NodeType):
    """The current frame as a float."""

    type_name = "testing.FrameValue"
    uses_frame = True
    outputs = (Output("value", float),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        return {"value": float(ctx.frame)}


class Fails(NodeType):
    """Raises when ``fail`` is set, otherwise passes its input through."""

    type_name = "testing.Fails"
    inputs = (Input("value", float),)
    outputs = (Output("value", float),)
    params = (Param("fail", "bool", True),)

    def compute(self, ctx: ComputeContext) -> dict[str, Any]:
        if ctx.params["fail"]:
            raise ZeroDivisionError("division by zero in a test node")
        return {"value": ctx.input("value")}


TEST_TYPES = (ArrayMesh, Number, Sum, FrameValue, Fails)


def register_all() -> None:
    for cls in TEST_TYPES:
        register(cls)


def unregister_all() -> None:
    for cls in TEST_TYPES:
        unregister(cls.type_name)

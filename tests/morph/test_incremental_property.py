"""Property: after any sequence of edits and frame changes, the incremental result equals
a freshly loaded copy of the graph evaluated once (bitwise)."""

from __future__ import annotations

import numpy as np
from _morph_helpers import bent, grid
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nodegraph_morph as ngm
from nodegraph_morph.fileformat import dumps, loads

NX, NY = 8, 6
V = NX * NY


def hierarchy(mode: str) -> ngm.Graph:
    """Two regions (K = 2 and K = 2 or 3), a leaf group each, a root; painted smoothed timing."""
    v, f = grid(NX, NY)
    g = ngm.Graph(settings={"frame_start": 0, "frame_end": 20})
    src = g.add_node("morphtest.ArrayMesh", name="src", vertices=v, faces=f)
    dst = g.add_node("morphtest.ArrayMesh", name="dst", vertices=bent(v), faces=f)
    root = g.add_node("morph.Group", name="root", mode=mode)
    halves = (np.arange(V // 2), np.arange(V // 2, V))
    for i, (ids, k) in enumerate(zip(halves, (2, 3 if mode == "space" else 2), strict=True)):
        base = g.add_node("morph.BaseCurves", name=f"base{i}", vertices="indices", indices=ids,
                          intermediate=k, up=(1, 0, 0))
        g.connect(src, "mesh", base, "source")
        g.connect(dst, "mesh", base, "target")
        grp = g.add_node("morph.Group", name=f"grp{i}", mode=mode)
        g.connect(base, "curves", grp, "members")
        g.connect(grp, "curves", root, "members")
    tm = g.add_node("morph.TimingMap", name="tm", source="painted", painted=np.zeros(V),
                    smooth_iterations=2, spread=10.0, duration=6.0, easing="smoothstep")
    g.connect(src, "mesh", tm, "mesh")
    morph = g.add_node("morph.CurveMorph", name="morph")
    g.connect(root, "curves", morph, "curves")
    g.connect(tm, "timing", morph, "timing")
    return g


offsets = st.floats(-0.3, 0.3, allow_nan=False)
vec = st.tuples(offsets, offsets, offsets)
operation = st.one_of(
    st.tuples(st.just("frame"), st.floats(-2, 22, allow_nan=False)),
    st.tuples(st.just("base"), st.integers(0, 1), st.integers(0, V // 2 - 1), vec),
    st.tuples(st.just("group"), st.sampled_from(["grp0", "grp1", "root"]), vec),
    st.tuples(st.just("paint"), st.lists(st.integers(0, V - 1), min_size=1, max_size=5),
              st.floats(0, 1, allow_nan=False)),
    st.tuples(st.just("target"), st.integers(0, V - 1), vec),
    st.tuples(st.just("duration"), st.lists(st.integers(0, V - 1), min_size=1, max_size=5),
              st.floats(-2, 2, allow_nan=False)),
)


def apply(g: ngm.Graph, op: tuple, state: dict) -> None:
    kind = op[0]
    if kind == "frame":
        state["frame"] = op[1]
    elif kind == "base":
        node = f"base{op[1]}"
        k = g.node(node).params["intermediate"]
        vertex = int(g.node(node).params["indices"][op[2]])
        g.set_params(node, edit_vertices=[vertex], edit_offsets=np.tile(op[3], (1, k, 1)))
    elif kind == "group":
        n = 4  # both modes here use 4-point control curves
        g.set_param(op[1], "edit", np.tile(op[2], (n - 2, 1)))
    elif kind == "paint":
        painted = np.array(g.node("tm").params["painted"])
        painted[op[1]] = op[2]
        g.set_param("tm", "painted", painted)
    elif kind == "duration":
        exponent = np.array(g.node("tm").params["painted_duration"]) if \
            g.node("tm").params["painted_duration"].size else np.zeros(V)
        exponent[op[1]] = op[2]
        g.set_param("tm", "painted_duration", exponent)
    else:
        target = np.array(g.node("dst").params["vertices"])
        target[op[1]] += op[2]
        g.set_param("dst", "vertices", target)


def check(mode: str, ops: list) -> None:
    g = hierarchy(mode)
    state = {"frame": 5.0}
    g.evaluate("morph", frame=state["frame"])
    for op in ops:
        apply(g, op, state)
        out = g.evaluate("morph", frame=state["frame"])
    copy = loads(dumps(g))
    fresh = copy.evaluate("morph", frame=state["frame"])
    assert _bits(out.vertices) == _bits(fresh.vertices)
    assert sorted(out.attributes) == sorted(fresh.attributes)
    for name, values in fresh.attributes.items():
        assert _bits(out.attributes[name]) == _bits(values), name
    # the control curves too (a direct-mode group computes its own when first read)
    controls, fresh_controls = g.evaluate("root").controls, copy.evaluate("root").controls
    assert sorted(controls) == sorted(fresh_controls)
    for gid, ctrl in fresh_controls.items():
        assert _bits(controls[gid].rest) == _bits(ctrl.rest), gid
        assert _bits(controls[gid].points) == _bits(ctrl.points), gid
        assert controls[gid].parent_path == ctrl.parent_path


def _bits(values: np.ndarray) -> bytes:
    """The exact bytes (signed zeros and all) of an array."""
    return np.ascontiguousarray(values).tobytes()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(operation, min_size=1, max_size=8))
def test_direct_hierarchy_incremental_equals_fresh(ops):
    check("direct", ops)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(operation, min_size=1, max_size=6))
def test_space_hierarchy_incremental_equals_fresh(ops):
    check("space", ops)

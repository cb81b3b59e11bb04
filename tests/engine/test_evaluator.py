"""Incremental evaluation: cached outputs, pushed dirtiness, Changes, stats."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import grid_mesh

import nodegraph_morph as ngm
from nodegraph_morph.errors import NodeComputeError


def diamond() -> ngm.Graph:
    """a -> left, a -> right, (left, right) -> total; b -> right."""
    g = ngm.Graph()
    a = g.add_node("testing.Number", name="a", value=1.0)
    b = g.add_node("testing.Number", name="b", value=10.0)
    left = g.add_node("testing.Sum", name="left")
    right = g.add_node("testing.Sum", name="right")
    total = g.add_node("testing.Sum", name="total")
    g.connect(a, "value", left, "terms")
    g.connect(a, "value", right, "terms")
    g.connect(b, "value", right, "terms")
    g.connect(left, "value", total, "terms")
    g.connect(right, "value", total, "terms")
    return g


def test_first_evaluation_computes_every_ancestor_once():
    g = diamond()
    assert g.evaluate("total") == 12.0
    assert sorted(g.last_stats.computed) == ["a", "b", "left", "right", "total"]
    assert all(n.full for n in g.last_stats.nodes)


def test_a_clean_graph_computes_nothing():
    g = diamond()
    g.evaluate("total")
    assert g.evaluate("total") == 12.0
    assert g.last_stats.computed == []


def test_editing_one_param_recomputes_only_its_downstream_nodes():
    g = diamond()
    g.evaluate("total")
    g.set_param("b", "value", 20.0)
    assert g.evaluate("total") == 22.0
    assert g.last_stats.computed == ["b", "right", "total"]


def test_only_nodes_upstream_of_the_request_are_computed():
    g = diamond()
    g.evaluate("total")
    g.set_param("a", "value", 2.0)
    assert g.evaluate("left") == 2.0
    assert g.last_stats.computed == ["a", "left"]
    # right and total are still dirty and catch up on the next request.
    assert g.evaluate("total") == 2.0 + 12.0
    assert g.last_stats.computed == ["right", "total"]


def test_setting_a_param_to_its_current_value_dirties_nothing():
    g = diamond()
    g.evaluate("total")
    g.set_param("a", "value", 1.0)
    g.evaluate("total")
    assert g.last_stats.computed == []


def test_connection_changes_dirty_the_destination_and_downstream():
    g = diamond()
    g.evaluate("total")
    g.disconnect("b", "value", "right", "terms")
    assert g.evaluate("total") == 2.0
    assert g.last_stats.computed == ["right", "total"]
    assert g.last_stats.node("right").full


def test_frame_changes_dirty_only_frame_dependent_nodes_and_downstream():
    g = diamond()
    frame = g.add_node("testing.FrameValue", name="frame")
    g.connect(frame, "value", "left", "extra")
    assert g.evaluate("total", frame=5) == 17.0
    assert g.evaluate("total", frame=7) == 19.0
    assert g.last_stats.computed == ["frame", "left", "total"]
    g.evaluate("total", frame=7)
    assert g.last_stats.computed == []


def mesh_graph(n: int = 5):
    v, f = grid_mesh(n)
    g = ngm.Graph(settings={"frame_start": 0, "frame_end": 10})
    src = g.add_node("testing.ArrayMesh", name="src", vertices=v, faces=f)
    dst = g.add_node("testing.ArrayMesh", name="dst", vertices=v + [0, 0, 1], faces=f)
    morph = g.add_node("mesh.LinearMorph", name="morph")
    g.connect(src, "mesh", morph, "source")
    g.connect(dst, "mesh", morph, "target")
    return g, v, f


def test_a_node_using_changes_recomputes_only_the_changed_vertices():
    g, v, _f = mesh_graph()
    g.evaluate("morph", frame=5)
    assert g.last_stats.rows("morph") == len(v)
    moved = v + [0, 0, 1]
    moved[[3, 7]] += [0, 2, 0]
    g.set_param("dst", "vertices", moved)
    out = g.evaluate("morph")
    assert g.last_stats.rows("morph") == 2
    assert not g.last_stats.node("morph").full
    expected = v + 0.5 * (moved - v)
    np.testing.assert_allclose(out.vertices, expected)


def test_incremental_rows_equal_a_full_recompute_bitwise():
    g, v, _f = mesh_graph()
    g.evaluate("morph", frame=3)
    rng = np.random.default_rng(1)
    target = v + [0, 0, 1]
    for _ in range(5):
        rows = rng.choice(len(v), size=3, replace=False)
        target = target.copy()
        target[rows] += rng.normal(size=(3, 3))
        g.set_param("dst", "vertices", target)
        incremental = g.evaluate("morph")
        fresh, _, _ = mesh_graph()
        fresh.set_param("dst", "vertices", target)
        full = fresh.evaluate("morph", frame=3)
        assert np.array_equal(incremental.vertices, full.vertices)


def test_changes_accumulate_while_a_consumer_is_not_evaluated():
    g, v, _f = mesh_graph()
    g.evaluate("morph", frame=5)
    t1 = v + [0, 0, 1]
    t1[0] += 1
    g.set_param("dst", "vertices", t1)
    g.evaluate("dst")  # the source side computes alone
    t2 = t1.copy()
    t2[4] += 1
    g.set_param("dst", "vertices", t2)
    g.evaluate("dst")
    out = g.evaluate("morph")
    assert g.last_stats.rows("morph") == 2  # rows 0 and 4 both reach the morph
    np.testing.assert_allclose(out.vertices, v + 0.5 * (t2 - v))


def test_evaluate_returns_a_copy_unless_asked_not_to():
    g, v, _f = mesh_graph()
    a = g.evaluate("morph", frame=0)
    b = g.evaluate("morph", frame=10)
    assert np.array_equal(a.vertices, v) and np.array_equal(b.vertices, v + [0, 0, 1])
    shared = g.evaluate("morph", copy=False)
    assert shared.vertices is g.evaluate("morph", copy=False).vertices


def test_stats_record_time_per_node():
    g, _v, _f = mesh_graph()
    g.evaluate("morph", frame=2)
    stats = g.last_stats
    assert stats.nodes_computed == 3 and stats.total_ms >= sum(n.ms for n in stats.nodes) * 0.5
    assert all(n.ms >= 0 for n in stats.nodes)
    assert "morph" in stats.summary()


def test_a_failing_node_is_named_and_the_graph_stays_usable():
    g = diamond()
    bad = g.add_node("testing.Fails", name="bad")
    g.connect("total", "value", bad, "value")
    with pytest.raises(NodeComputeError, match="node 'bad': ZeroDivisionError") as info:
        g.evaluate(bad)
    assert info.value.node_name == "bad"
    assert "bad" in {g.node(i).name for i in g.errors}
    assert g.evaluate("total") == 12.0  # upstream results are kept
    g.set_param(bad, "fail", False)
    assert g.evaluate(bad) == 12.0
    assert g.errors == {}


def test_an_unconnected_required_input_is_a_clear_error():
    g = ngm.Graph()
    g.add_node("mesh.LinearMorph", name="morph")
    with pytest.raises(NodeComputeError, match="node 'morph': input 'source' is not connected"):
        g.evaluate("morph")


def test_mismatched_meshes_name_both_counts():
    v, f = grid_mesh(4)
    v2, f2 = grid_mesh(5)
    g = ngm.Graph()
    a = g.add_node("testing.ArrayMesh", name="a", vertices=v, faces=f)
    b = g.add_node("testing.ArrayMesh", name="b", vertices=v2, faces=f2)
    m = g.add_node("mesh.LinearMorph", name="m")
    g.connect(a, "mesh", m, "source")
    g.connect(b, "mesh", m, "target")
    with pytest.raises(NodeComputeError, match="'source' has 16 vertices but 'target' has 25"):
        g.evaluate(m)



def _recorder_graph():
    """A graph of one node that records the params each compute is told have changed."""
    from nodegraph_morph.node import NodeType, Output
    from nodegraph_morph.params import Param
    from nodegraph_morph.registry import register, unregister

    seen: list[set[str]] = []

    class Recorder(NodeType):
        type_name = "testing.Recorder"
        outputs = (Output("value", float),)
        params = (Param("a", "array", np.zeros((2, 3)), dtype="f", shape=(None, 3)),
                  Param("b", "float", 0.0))

        def compute(self, ctx):
            seen.append(set(ctx.changed_params))
            return {"value": 0.0}

    register(Recorder)
    g = ngm.Graph()
    g.add_node("testing.Recorder", name="r")
    g.evaluate("r")
    seen.clear()
    return g, seen, lambda: unregister("testing.Recorder")


@pytest.mark.parametrize("edits, computes", [
    ([("a", [[1, 2, 3], [4, 5, 6]])], [{"a"}]),
    ([("a", [[1, 2, 3], [4, 5, 6]]), ("b", 2.0)], [{"a", "b"}]),
    ([("a", [[1, 2, 3], [4, 5, 6]]), ("a", [[1, 2, 3], [4, 5, 7]])], [{"a"}]),
    ([("b", 2.0), ("b", 0.0)], [set()]),               # set and set back: none changed
    ([("a", [[-0.0, 0, 0], [0, 0, 0]])], []),           # an equal value: nothing to compute
])
def test_a_compute_is_told_exactly_which_params_changed_since_the_last(edits, computes):
    g, seen, done = _recorder_graph()
    try:
        for name, value in edits:
            g.set_param("r", name, value)
        g.evaluate("r")
        assert seen == computes
    finally:
        done()

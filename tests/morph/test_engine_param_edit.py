"""Engine fix made for the morph's incremental path (nodegraph_morph/graph.py)."""

from __future__ import annotations

from _morph_helpers import morph_graph


def test_a_param_edit_keeps_the_cached_topological_order_but_bumps_the_revision():
    g, n = morph_graph()
    order = g.topological_order()
    revision = g.revision
    g.set_param(n["base"], "intermediate", 3)
    assert g.topological_order() is order
    assert g.revision == revision + 1
    assert g.evaluate(n["base"]).blocks[0].point_count == 5
    g.remove_node(n["morph"])
    assert n["morph"].id not in g.topological_order()

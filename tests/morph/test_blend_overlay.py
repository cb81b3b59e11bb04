"""morph.BlendOverlay: weighted blend-shape deltas on top of a mesh, incrementally."""

from __future__ import annotations

import numpy as np
import pytest
from _morph_helpers import bent, morph_graph

import nodegraph_morph as ngm


def overlay_graph():
    g, n = morph_graph()
    detail = n["v"].copy()
    detail[:, 1] += 0.1 * n["v"][:, 0]
    det = g.add_node("morphtest.ArrayMesh", name="detail", vertices=detail, faces=n["f"])
    blend = g.add_node("morph.BlendOverlay", name="blend", weight=0.5)
    g.connect(n["morph"], "mesh", blend, "mesh")
    g.connect(n["src"], "mesh", blend, "reference")
    g.connect(det, "mesh", blend, "targets")
    return g, n, blend, detail


def test_adds_weighted_deltas_and_keeps_the_feedback_attributes():
    g, n, blend, detail = overlay_graph()
    out = g.evaluate(blend, frame=25.0)
    assert np.allclose(out.vertices, bent(n["v"]) + 0.5 * (detail - n["v"]))
    assert "covered" in out.attributes


def test_weight_map_and_mask_limit_the_overlay():
    g, n, blend, _detail = overlay_graph()
    weights = np.zeros(120)
    weights[:10] = 1.0
    g.set_param(blend, "weight_map", weights)
    out = g.evaluate(blend, frame=25.0)
    assert np.array_equal(out.vertices[10:], bent(n["v"])[10:])
    mask = np.zeros(120, bool)
    mask[:5] = True
    sel = g.add_node("morphtest.Selection", mask=mask)
    g.connect(sel, "selection", blend, "mask")
    out = g.evaluate(blend, frame=25.0)
    assert np.array_equal(out.vertices[5:], bent(n["v"])[5:])
    assert not np.array_equal(out.vertices[:5], bent(n["v"])[:5]) or np.all(n["v"][:5, 0] == 0)


def test_recomputes_only_the_rows_the_incoming_mesh_changed():
    g, n, blend, _detail = overlay_graph()
    g.evaluate(blend, frame=12.0)
    g.set_params(n["base"], edit_vertices=[66], edit_offsets=[[[0, 0.1, 0], [0, 0.1, 0]]])
    g.evaluate(blend, frame=12.0)
    assert g.last_stats.rows("blend") == 1


def test_a_wrong_size_weight_map_is_refused():
    g, _n, blend, _detail = overlay_graph()
    g.set_param(blend, "weight_map", np.ones(7))
    with pytest.raises(ngm.NodeComputeError, match="weight_map"):
        g.evaluate(blend)

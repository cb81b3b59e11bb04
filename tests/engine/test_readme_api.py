"""The README's Python API example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def python_block(containing: str) -> str:
    """The README's Python code block that contains ``containing``."""
    text = (REPO / "README.md").read_text()
    blocks = [b for b in re.findall(r"```python\n(.*?)```", text, flags=re.S) if containing in b]
    assert len(blocks) == 1, f"expected one README block with {containing!r}"
    return blocks[0]


def test_the_api_example_runs(tmp_path: Path, monkeypatch, capsys):
    code = python_block("my_morph.json").replace("data/meshes/", f"{REPO}/data/meshes/")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert (tmp_path / "my_morph.json").exists()
    g, g2 = namespace["g"], namespace["g2"]
    assert np.array_equal(g.evaluate("morph").vertices, g2.evaluate("morph").vertices)
    assert "morph" in capsys.readouterr().out


def test_the_node_type_example_registers_and_runs():
    from nodegraph_morph import registry

    namespace: dict = {}
    exec(compile(python_block("studio.Offset"), "README.md", "exec"), namespace)
    try:
        import nodegraph_morph as ngm

        g = ngm.Graph()
        src = g.add_node("mesh.MeshFile", path=str(REPO / "data/meshes/spot.obj"))
        off = g.add_node("studio.Offset", by=(1.0, 0.0, 0.0))
        g.connect(src, "mesh", off, "mesh")
        moved, original = g.evaluate(off), g.evaluate(src)
        np.testing.assert_allclose(moved.vertices - original.vertices, [[1.0, 0.0, 0.0]] * 2930)
    finally:
        registry.unregister("studio.Offset")


def test_the_curve_morph_example_runs_and_a_group_edit_recomputes_only_downstream(
        monkeypatch, capsys):
    code = python_block("morph.CurveMorph").replace("data/meshes/", f"{REPO}/data/meshes/")
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    g = namespace["g"]
    assert g.last_stats.computed == ["jaw", "morph"]
    moved = namespace["mesh"].vertices - g.evaluate("neutral").vertices
    assert np.abs(moved).max() > 0.1

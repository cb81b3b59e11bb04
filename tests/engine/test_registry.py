"""The node-type registry and third-party plug-ins through entry points."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest

import nodegraph_morph as ngm
from nodegraph_morph import registry
from nodegraph_morph.errors import UnknownNodeTypeError
from nodegraph_morph.node import NodeType, Output

PLUGIN = textwrap.dedent(
    '''
    from nodegraph_morph.node import NodeType, Output
    from nodegraph_morph.registry import register

    @register
    class Answer(NodeType):
        """Outputs 42."""
        type_name = "studio.Answer"
        outputs = (Output("value", float),)

        def compute(self, ctx):
            return {"value": 42.0}
    '''
)


def install_fake_distribution(root: Path, name: str, entry: str) -> None:
    """A minimal installed distribution with one ``nodegraph_morph.nodes`` entry point."""
    dist = root / f"{name}-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[nodegraph_morph.nodes]\n{name} = {entry}\n")


def test_types_are_found_by_their_stable_names():
    assert registry.get("mesh.MeshFile").type_name == "mesh.MeshFile"
    assert "mesh.LinearMorph" in registry.all_types()


def test_an_unknown_type_suggests_close_names():
    with pytest.raises(UnknownNodeTypeError, match="did you mean mesh.MeshFile"):
        registry.get("mesh.Meshfile")


def test_a_third_party_package_registers_through_its_entry_point(tmp_path: Path, monkeypatch):
    (tmp_path / "studio_nodes.py").write_text(PLUGIN)
    install_fake_distribution(tmp_path, "studio_nodes", "studio_nodes")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        registry.load_plugins(force=True)
        assert "studio.Answer" in registry.all_types()
        g = ngm.Graph()
        assert g.evaluate(g.add_node("studio.Answer")) == 42.0
    finally:
        registry.unregister("studio.Answer")
        sys.modules.pop("studio_nodes", None)


def test_a_broken_plug_in_is_reported_not_fatal(tmp_path: Path, monkeypatch):
    (tmp_path / "broken_nodes.py").write_text("raise RuntimeError('oops')\n")
    install_fake_distribution(tmp_path, "broken_nodes", "broken_nodes")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.load_plugins(force=True)
    assert "RuntimeError: oops" in registry.plugin_errors()["broken_nodes"]
    assert "mesh.MeshFile" in registry.all_types()
    registry._plugin_errors.pop("broken_nodes")


def test_declarations_are_checked_at_registration():
    class Bad(NodeType):
        type_name = "nodot"

    with pytest.raises(TypeError, match="family.Name"):
        registry.register(Bad)

    class Twice(NodeType):
        type_name = "testing.Twice"
        outputs = (Output("x", float), Output("x", float))

    with pytest.raises(TypeError, match="duplicate output"):
        registry.register(Twice)

    class Clash(NodeType):
        type_name = "mesh.MeshFile"

    with pytest.raises(TypeError, match="already registered"):
        registry.register(Clash)

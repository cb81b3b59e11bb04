"""``nodegraph-morph edit [GRAPH]`` opens the editor on the graph."""

from __future__ import annotations

import sys

from PySide6 import QtWidgets

from nodegraph_morph.cli import main
from nodegraph_morph.gui.main_window import MainWindow


def _run_once(monkeypatch, seen):
    def fake_exec(self=None):
        windows = [w for w in QtWidgets.QApplication.topLevelWidgets()
                   if isinstance(w, MainWindow) and w.isVisible()]
        window = windows[-1]
        window.evaluate_now()
        seen.append((window.document.path, len(window.document.graph), window.last_result))
        window.close()
        return 0

    monkeypatch.setattr(QtWidgets.QApplication, "exec", fake_exec)
    monkeypatch.setattr(sys, "excepthook", sys.excepthook)  # run_editor installs its own


def test_the_edit_command_opens_the_example_graph(qapp, settings, monkeypatch, example_path):
    seen = []
    _run_once(monkeypatch, seen)
    assert main(["edit", str(example_path)]) == 0
    path, count, result = seen[0]
    assert path == example_path and count == 3
    assert result.error is None and result.vertices.shape == (6890, 3)


def test_the_edit_command_without_a_graph_starts_empty(qapp, settings, monkeypatch):
    seen = []
    _run_once(monkeypatch, seen)
    assert main(["edit"]) == 0
    assert seen[0][0] is None and seen[0][1] == 0

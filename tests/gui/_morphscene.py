"""A small curve morph for the viewport-tool tests, and helpers to drive the viewport."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtTest

LEFT = QtCore.Qt.LeftButton


def build_morph(doc, n: int = 20, covered: int = 30) -> dict[str, str]:
    """grid (n x n, XZ plane) -> scaled copy; BaseCurves over the first ``covered`` vertices
    feeding a CurveMorph that carries the display flag. Returns the node ids by role."""
    grid = doc.add_node("guitest.Grid", (-600, 0), "grid", n=n, size=2.0)
    big = doc.add_node("guitest.Scale", (-400, 100), "big", factor=1.2)
    doc.connect(grid, "mesh", big, "mesh")
    curves = doc.add_node("morph.BaseCurves", (-200, 0), "first", vertices="indices",
                          indices=np.arange(covered), intermediate=1, kind="linear")
    doc.connect(grid, "mesh", curves, "source")
    doc.connect(big, "mesh", curves, "target")
    morph = doc.add_node("morph.CurveMorph", (200, 0), "morph")
    doc.connect(curves, "curves", morph, "curves")
    doc.set_display(morph)
    return {"grid": grid, "big": big, "curves": curves, "morph": morph}


def settle(window, qtbot):
    """Evaluate now (the test windows evaluate synchronously) and wait for a paint."""
    window.request_evaluation()
    vp = window.viewport
    drawn = vp.frames_drawn
    vp.update()
    qtbot.waitUntil(lambda: vp.frames_drawn > drawn, timeout=5000)


def top_view(window, qtbot):
    """Look straight down at the XZ plane, framed."""
    vp = window.viewport
    vp.camera.pitch = 89.9
    vp.camera.yaw = 0.0
    vp.frame_all()
    settle(window, qtbot)


def point(x: float, y: float) -> QtCore.QPoint:
    return QtCore.QPoint(round(x), round(y))


def drag(vp, path, modifiers=QtCore.Qt.NoModifier) -> None:
    """Press at path[0], move through the points, release at the last (left button)."""
    pts = [point(*p) for p in path]
    QtTest.QTest.mousePress(vp, LEFT, modifiers, pts[0])
    for p in pts[1:]:
        QtTest.QTest.mouseMove(vp, p)
    QtTest.QTest.mouseRelease(vp, LEFT, modifiers, pts[-1])


def projected(vp, vertices=None) -> np.ndarray:
    """(V, 2) pixels of the shown vertices with the viewport's camera."""
    verts = vp.vertices if vertices is None else vertices
    return vp.camera.project(np.asarray(verts, dtype=float))[0]

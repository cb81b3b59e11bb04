"""Drive the editor like a user: real mouse events on the canvas, engine-state snapshots."""

from __future__ import annotations

import json
from typing import Any

from PySide6 import QtCore, QtTest

from nodegraph_morph.fileformat import graph_to_dict
from nodegraph_morph.graph import Graph

LEFT = QtCore.Qt.LeftButton


def state(graph: Graph) -> dict[str, Any]:
    """Everything a graph file records, in a form that ignores list order where order has no
    meaning (node order, link order across ports) but keeps multi-input order."""
    doc = graph_to_dict(graph)
    multi = {}
    for node in graph.nodes:
        for port in node.type.inputs:
            if port.multi:
                multi[f"{node.id}.{port.name}"] = [
                    f"{k.src}.{k.src_port}" for k in graph.links_into(node, port.name)]
    return {
        "nodes": {n["id"]: json.dumps(n, sort_keys=True) for n in doc["nodes"]},
        "edges": sorted(json.dumps(e) for e in doc["edges"]),
        "multi": multi,
        "settings": doc["settings"],
        "editor": json.dumps(doc["editor"], sort_keys=True),
    }


def _view_point(canvas, scene_point) -> QtCore.QPoint:
    return canvas.viewer.mapFromScene(scene_point)


def port_point(canvas, node_id: str, port: str, output: bool) -> QtCore.QPoint:
    """Viewport pixel at the centre of a node's port."""
    item = canvas.port_item(node_id, port, output)
    return _view_point(canvas, item.sceneBoundingRect().center())


def node_point(canvas, node_id: str) -> QtCore.QPoint:
    """Viewport pixel on a node's title bar."""
    item = canvas.canvas_node(node_id).view
    rect = item.sceneBoundingRect()
    return _view_point(canvas, QtCore.QPointF(rect.center().x(), rect.top() + 8))


def drag(widget, start: QtCore.QPoint, end: QtCore.QPoint, steps: int = 8,
         modifiers=QtCore.Qt.NoModifier) -> None:
    """Press at ``start``, move in steps, release at ``end`` (left button)."""
    QtTest.QTest.mousePress(widget, LEFT, modifiers, start)
    for i in range(1, steps + 1):
        p = QtCore.QPoint(start.x() + (end.x() - start.x()) * i // steps,
                          start.y() + (end.y() - start.y()) * i // steps)
        QtTest.QTest.mouseMove(widget, p)
    QtTest.QTest.mouseRelease(widget, LEFT, modifiers, end)


def drag_pipe(canvas, src: tuple[str, str], dst: tuple[str, str]) -> None:
    """Drag a pipe from output ``src`` = (node id, port) to input ``dst``."""
    drag(canvas.viewer.viewport(), port_point(canvas, *src, True),
         port_point(canvas, *dst, False))


def drag_node(canvas, node_id: str, dx: int, dy: int) -> None:
    start = node_point(canvas, node_id)
    drag(canvas.viewer.viewport(), start, start + QtCore.QPoint(dx, dy))


def show_all(canvas) -> None:
    """Zoom the canvas to 1:1 and centre it on the nodes, so every port is on screen."""
    canvas.viewer.reset_zoom()
    nodes = canvas.node_graph.all_nodes()
    if nodes:
        canvas.viewer.center_selection([n.view for n in nodes])

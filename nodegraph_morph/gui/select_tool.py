"""Select vertices or faces in the viewport and make base curves of them; group curves.

Two tools share the gestures (Houdini's modifiers):

* **box**: left drag draws a rectangle; **paint** (brush): left drag selects
  what passes under the circle. A click without a drag picks the element under
  the cursor; a click on nothing clears. Shift adds, Ctrl removes, no modifier
  replaces. Only what is visible is selected: every element is projected with
  the camera and compared with the depth buffer in one pass.
* the mesh shows what is left to set up: vertices without a curve in orange,
  curves without a group in blue, grouped ones grey, the selection in yellow
  (:func:`nodegraph_morph.gui.morph_setup.setup_colors`).

:class:`SelectTool` (``S``) selects vertices or faces (``V`` switches); Enter
asks for K in a small dialog and creates a ``morph.BaseCurves`` node over the
selection, wired into the displayed morph (one undo step). With no morph yet
(only meshes, the source mesh displayed) the same dialog also asks for the
target mesh and the curve kind, and the step creates the BaseCurves and a new
``morph.CurveMorph`` and displays the morph
(:func:`nodegraph_morph.gui.morph_setup.add_base_curves`).
:class:`GroupTool` (``G``) selects curve sets: touching a vertex selects every
curve of the node that feeds the morph with it; Enter creates a ``morph.Group``
of them between those nodes and the morph (one undo step).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from nodegraph_morph.gui import morph_setup as ms
from nodegraph_morph.gui.brush import dab_centres, screen_dab
from nodegraph_morph.gui.screen_select import combine, elements, rect_mask
from nodegraph_morph.gui.tool_registry import register_tool
from nodegraph_morph.gui.tool_support import (
    DepthSnapshot,
    draw_hud,
    restore_colors,
    show_colors,
    status,
)
from nodegraph_morph.gui.tools import ViewportTool

if TYPE_CHECKING:
    from nodegraph_morph.gui.worker import EvalResult

__all__ = ["CurveOptions", "CurveOptionsDialog", "GroupTool", "SelectTool", "ask_curve_options"]

LEFT = QtCore.Qt.LeftButton
PICK_RADIUS = 10.0      # pixels: a click picks the nearest visible element this close
CLICK_PIXELS = 3.0      # a press and release closer than this is a click, not a box


@dataclass(frozen=True)
class CurveOptions:
    """The answer of the create-curves dialog: K, whether to skip covered vertices and,
    when a curve morph is started from meshes, the target mesh's node id and the kind."""

    k: int
    skip_covered: bool = True
    target: str | None = None
    kind: str = ms.DEFAULT_KIND


class CurveOptionsDialog(QtWidgets.QDialog):
    """The create-curves dialog (:func:`ask_curve_options`); its widgets are attributes.

    Attributes:
        k: spin box, K; skip: check box, skip covered vertices.
        target: combo box of ``targets`` (``None`` when no target is asked);
        kind: combo box of the curve kinds (only with ``target``).
    """

    def __init__(self, parent: QtWidgets.QWidget | None, selected: int, covered: int,
                 default_k: int, element: str, targets: Sequence[tuple[str, str]] = (),
                 source: str = "") -> None:
        super().__init__(parent)
        self.setWindowTitle("Start a curve morph" if targets else "Create base curves")
        form = QtWidgets.QFormLayout(self)
        form.addRow(QtWidgets.QLabel(f"{selected} {element} selected"))
        self.target: QtWidgets.QComboBox | None = None
        self.kind: QtWidgets.QComboBox | None = None
        if targets:
            if source:
                form.addRow("Source mesh", QtWidgets.QLabel(source))
            self.target = QtWidgets.QComboBox()
            for key, label in targets:
                self.target.addItem(label, key)
            self.target.setToolTip("the mesh the vertices travel to (same vertex count and "
                                   "faces as the source)")
            form.addRow("Target mesh", self.target)
            self.kind = QtWidgets.QComboBox()
            self.kind.addItems(list(ms.curve_kinds()))
            self.kind.setCurrentText(ms.DEFAULT_KIND)
            form.addRow("Curve kind", self.kind)
        self.k = QtWidgets.QSpinBox()
        self.k.setRange(0, 32)
        self.k.setValue(default_k)
        self.k.setToolTip("intermediate control points per curve; 0 = straight lines")
        form.addRow("Intermediate points K (0 = straight)", self.k)
        self.skip = QtWidgets.QCheckBox(f"Skip the {covered} vertices that already have curves")
        self.skip.setChecked(True)
        self.skip.setEnabled(covered > 0)
        self._covered = covered
        form.addRow(self.skip)
        self.skip.setVisible(covered > 0)   # nothing to skip: no line that says "the 0"
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.Ok
                                             | QtWidgets.QDialogButtonBox.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def options(self) -> CurveOptions:
        """The answer the widgets give now."""
        return CurveOptions(
            self.k.value(), self.skip.isChecked() and self._covered > 0,
            self.target.currentData() if self.target is not None else None,
            self.kind.currentText() if self.kind is not None else ms.DEFAULT_KIND)


def ask_curve_options(parent: QtWidgets.QWidget | None, selected: int, covered: int,
                      default_k: int, element: str, targets: Sequence[tuple[str, str]] = (),
                      source: str = "") -> CurveOptions | None:
    """The create-curves dialog: K (0 = straight curves), skip vertices that already have
    curves; with ``targets`` ((node id, label) pairs) also the target mesh (the first
    preselected) and the curve kind. ``None`` if cancelled."""
    dialog = CurveOptionsDialog(parent, selected, covered, default_k, element, targets, source)
    try:
        return dialog.options() if dialog.exec() == QtWidgets.QDialog.Accepted else None
    finally:
        dialog.deleteLater()


def _op(modifiers: Any) -> str:
    if modifiers & QtCore.Qt.ControlModifier:
        return "remove"
    if modifiers & QtCore.Qt.ShiftModifier:
        return "add"
    return "replace"


class _PickTool(ViewportTool):
    """Box and brush gestures over the visible elements; subclasses say what a hit means.

    Attributes:
        gesture: ``"box"`` or ``"paint"``; radius: brush radius in pixels.
        ownership: which producer's curve moves each vertex (from the last result).
    """

    wants_curves = True
    element = "vertices"

    def __init__(self) -> None:
        super().__init__()
        self.gesture = "box"
        self.radius = 30.0
        self.ownership: ms.CurveOwnership | None = None
        self.morph_id: str | None = None
        self._press: QtCore.QPointF | None = None
        self._cursor: QtCore.QPointF | None = None
        self._depth: DepthSnapshot | None = None
        self._points: np.ndarray | None = None
        self._op = "replace"
        self._carried = 0.0

    # -- lifecycle -------------------------------------------------------------------------
    def activate(self, viewport: Any) -> None:
        super().activate(viewport)
        self._was_tracking = viewport.hasMouseTracking()
        viewport.setMouseTracking(True)
        if viewport.result is not None:
            self.mesh_changed(viewport.result)

    def deactivate(self) -> None:
        vp = self.viewport
        if vp is not None:
            vp.setMouseTracking(self._was_tracking)
            restore_colors(vp)
        super().deactivate()

    def mesh_changed(self, result: EvalResult) -> None:
        n = len(result.vertices) if result.vertices is not None else 0
        self.morph_id = result.curve_node
        sets = result.curve_sets
        self.ownership = ms.ownership_from_sets(sets, n) if result.curve_node else None
        self._sync_size()
        self.recolor()

    # -- what subclasses define ----------------------------------------------------------------
    def _sync_size(self) -> None:
        """Resize the selection to the shown mesh."""

    def hit(self, hits: np.ndarray, op: str) -> None:
        """Combine ``hits`` (N,) bool over the elements with the selection."""

    def vertex_selection(self) -> np.ndarray | None:
        """(V,) bool vertices to show as selected."""
        return None

    def state_text(self) -> str:
        return ""

    key_lines: tuple[str, ...] = ()

    # -- colours -----------------------------------------------------------------------------
    def recolor(self) -> None:
        vp = self.viewport
        if vp is None or vp.vertices is None:
            return
        colors, legend = ms.setup_colors(self.ownership, len(vp.vertices),
                                         self.vertex_selection())
        show_colors(vp, colors)
        vp.legend.set_legend(legend if self.ownership is not None else None)

    # -- gestures ----------------------------------------------------------------------------
    def _element_points(self) -> np.ndarray | None:
        vp = self.viewport
        if vp is None or vp.vertices is None or vp.mesh_item.topology is None:
            return None
        return elements(vp.vertices, vp.mesh_item.topology.faces, self.element)

    def _visible(self) -> tuple[np.ndarray, np.ndarray]:
        assert self._depth is not None and self._points is not None
        return self._depth.visible(self._points)

    def mouse_press(self, event: QtGui.QMouseEvent) -> bool:
        if event.button() != LEFT:
            return False
        self._points = self._element_points()
        if self._points is None:
            return False
        self._press = self._cursor = event.position()
        self._op = _op(event.modifiers())
        self._depth = DepthSnapshot(self.viewport)
        if self.gesture == "paint":
            self._px, self._vis = self._visible()
            if self._op == "replace":
                self.hit(np.zeros(len(self._points), bool), "replace")
                self._op = "add"
            self._carried = 0.0
            self._dab(np.array([[self._press.x(), self._press.y()]]))
        self.viewport.update()
        return True

    def _dab(self, centres: np.ndarray) -> None:
        hits = np.zeros(len(self._points), dtype=bool)
        for c in centres:
            rows, _w = screen_dab(self._px, (c[0], c[1]), self.radius, self._vis, "constant")
            hits[rows] = True
        if hits.any():
            self.hit(hits, self._op)
            self.recolor()

    def mouse_move(self, event: QtGui.QMouseEvent) -> bool:
        pos = event.position()
        if self._press is not None and self.gesture == "paint":
            a = np.array([self._cursor.x(), self._cursor.y()])
            b = np.array([pos.x(), pos.y()])
            centres, self._carried = dab_centres(a, b, max(self.radius / 4.0, 1.0),
                                                 self._carried)
            self._dab(centres)
        self._cursor = pos
        self.viewport.update()
        return True

    def mouse_release(self, event: QtGui.QMouseEvent) -> bool:
        if self._press is None:
            return False
        pos = event.position()
        if self.gesture == "box":
            px, vis = self._visible()
            press = self._press
            if abs(pos.x() - press.x()) < CLICK_PIXELS and abs(pos.y() - press.y()) < CLICK_PIXELS:
                d = np.hypot(px[:, 0] - pos.x(), px[:, 1] - pos.y())
                d[~vis] = np.inf
                hits = np.zeros(len(px), dtype=bool)
                if d.size and d.min() <= PICK_RADIUS:
                    hits[np.argmin(d)] = True
            else:
                hits = rect_mask(px, (press.x(), press.y()), (pos.x(), pos.y())) & vis
            self.hit(hits, self._op)
            self.recolor()
        self._press = None
        self._depth = None
        self.viewport.update()
        return True

    def wheel(self, event: QtGui.QWheelEvent) -> bool:
        if self.gesture == "paint" and event.modifiers() & QtCore.Qt.ControlModifier:
            steps = event.angleDelta().y() / 120.0
            self.radius = float(np.clip(self.radius * 1.15 ** steps, 2.0, 1000.0))
            self.viewport.update()
            return True
        return False

    def select_visible(self, op: str = "replace") -> None:
        """Select every element seen now (Ctrl+A)."""
        self._points = self._element_points()
        if self._points is None:
            return
        self._depth = DepthSnapshot(self.viewport)
        px, vis = self._visible()
        w, h = self.viewport.width(), self.viewport.height()
        self.hit(vis & rect_mask(px, (0.0, 0.0), (w, h)), op)
        self._depth = None
        self.recolor()

    def key_press(self, event: QtGui.QKeyEvent) -> bool:
        key = event.key()
        mods = event.modifiers() & ~QtCore.Qt.KeypadModifier
        if key == QtCore.Qt.Key_A and mods == QtCore.Qt.ControlModifier:
            self.select_visible()
            self.viewport.update()
            return True
        if mods:
            return False
        if key == QtCore.Qt.Key_B:
            self.gesture = "box"
        elif key == QtCore.Qt.Key_P:
            self.gesture = "paint"
        elif key == QtCore.Qt.Key_BracketLeft:
            self.radius = max(self.radius / 1.2, 2.0)
        elif key == QtCore.Qt.Key_BracketRight:
            self.radius = min(self.radius * 1.2, 1000.0)
        elif key in (QtCore.Qt.Key_Return, QtCore.Qt.Key_Enter):
            self.apply()
        elif key == QtCore.Qt.Key_Escape and self.has_selection():
            self.clear()
        else:
            return False
        self.viewport.update()
        return True

    def has_selection(self) -> bool:
        return False

    def clear(self) -> None:
        self.recolor()

    def apply(self) -> None:
        """What Enter does."""

    # -- drawing -----------------------------------------------------------------------------
    def paint_overlay(self, painter: QtGui.QPainter) -> None:
        painter.setRenderHint(QtGui.QPainter.Antialiasing)
        cursor = self._cursor
        if self._press is not None and self.gesture == "box" and cursor is not None:
            painter.setPen(QtGui.QPen(QtGui.QColor(255, 240, 150), 1.0, QtCore.Qt.DashLine))
            painter.setBrush(QtGui.QColor(255, 240, 150, 30))
            painter.drawRect(QtCore.QRectF(self._press, cursor).normalized())
        if self.gesture == "paint" and cursor is not None:
            painter.setPen(QtGui.QPen(QtGui.QColor(255, 240, 150), 1.5))
            painter.setBrush(QtCore.Qt.NoBrush)
            painter.drawEllipse(cursor, self.radius, self.radius)
        draw_hud(painter, [self.state_text(), *self.key_lines])


class SelectTool(_PickTool):
    """Select vertices or faces; Enter makes base curves of them (see the module docs).

    Attributes:
        element: ``"vertices"`` or ``"faces"``.
        selection: (N,) bool over the vertices or faces of the shown mesh.
        ask: the K dialog, ``ask(parent, selected, covered, default_k, element)`` ->
            :class:`CurveOptions` or ``None`` (replace it to script the answer); when
            there is no morph to add to, it is also given ``targets=`` ((node id, label)
            pairs) and ``source=`` (the source mesh's label) keywords.
        created: ids of the BaseCurves nodes made; created_morphs: of the CurveMorphs.
    """

    name = "select_curves"
    label = "Select / create curves"
    shortcut = "S"
    help = "box (B) or paint (P) select vertices/faces (V); Enter: create base curves"
    help_lines = (
        ("Drag", "box select (B) / paint select (P)"),
        ("Shift / Ctrl + drag", "add to / remove from the selection"),
        ("Click", "pick one; click on nothing: clear"),
        ("V", "vertices or faces"),
        ("Ctrl+A", "select everything visible"),
        ("[  ]  /  Ctrl + wheel", "brush radius"),
        ("Enter", "create base curves of the selection (asks K; no morph yet: also the "
                  "target mesh)"),
        ("Esc", "clear the selection"),
    )
    key_lines = ("B box  P paint  V vertices/faces  Shift add  Ctrl remove  Ctrl+A all  "
                 "Enter create curves  Esc clear",)

    def __init__(self) -> None:
        super().__init__()
        self.element = "vertices"
        self.selection = np.zeros(0, dtype=bool)
        self.ask = ask_curve_options
        self.created: list[str] = []
        self.created_morphs: list[str] = []

    def _count(self) -> int:
        vp = self.viewport
        if vp is None or vp.vertices is None or vp.mesh_item.topology is None:
            return 0
        return len(vp.vertices) if self.element == "vertices" else \
            len(vp.mesh_item.topology.faces)

    def _sync_size(self) -> None:
        n = self._count()
        if self.selection.shape[0] != n:
            self.selection = np.zeros(n, dtype=bool)

    def hit(self, hits: np.ndarray, op: str) -> None:
        self._sync_size()
        self.selection = combine(self.selection, hits, op)

    def has_selection(self) -> bool:
        return bool(self.selection.any())

    def clear(self) -> None:
        self.selection[:] = False
        self.recolor()

    def selected_ids(self) -> np.ndarray:
        return np.flatnonzero(self.selection)

    def vertex_selection(self) -> np.ndarray | None:
        vp = self.viewport
        if vp is None or vp.vertices is None:
            return None
        if self.element == "vertices":
            return self.selection if self.selection.shape[0] == len(vp.vertices) else None
        mask = np.zeros(len(vp.vertices), dtype=bool)
        faces = vp.mesh_item.topology.faces
        if self.selection.shape[0] == len(faces):
            mask[faces[self.selection].ravel()] = True
        return mask

    def set_element(self, element: str) -> None:
        """Switch vertices <-> faces, keeping what is selected (faces with every vertex
        selected; the vertices of selected faces)."""
        if element == self.element:
            return
        vp = self.viewport
        vertex_mask = self.vertex_selection()
        self.element = element
        if vp is None or vertex_mask is None or vp.mesh_item.topology is None:
            self.selection = np.zeros(self._count(), dtype=bool)
        elif element == "faces":
            self.selection = vertex_mask[vp.mesh_item.topology.faces].all(axis=1)
        else:
            self.selection = vertex_mask
        self.recolor()

    def key_press(self, event: QtGui.QKeyEvent) -> bool:
        mods = event.modifiers() & ~QtCore.Qt.KeypadModifier
        if event.key() == QtCore.Qt.Key_V and not mods:
            self.set_element("faces" if self.element == "vertices" else "vertices")
            self.viewport.update()
            return True
        return super().key_press(event)

    def state_text(self) -> str:
        n = int(self.selection.sum())
        where = "" if self.morph_id else "   (Enter starts a curve morph: asks the target)"
        return f"Select {self.element} ({self.gesture}): {n} selected{where}"

    def menu_actions(self) -> list[tuple[str, Any]]:
        return [("Create curves", self.apply),
                ("Faces" if self.element == "vertices" else "Vertices",
                 lambda: self.set_element("faces" if self.element == "vertices"
                                          else "vertices"))]

    def apply(self) -> str | None:
        """Create base curves of the selection (asks K, and the target mesh when there is
        no morph to add to); returns the new BaseCurves node's id."""
        vp = self.viewport
        if vp is None:
            return None
        doc = vp.document
        shown = doc.display_node()
        try:
            plan = ms.plan_base_curves(doc.graph, shown.id if shown is not None else None)
        except ms.SetupError as exc:
            status(vp, str(exc))
            return None
        ids = self.selected_ids()
        if ids.size == 0:
            status(vp, "nothing selected: drag a box or paint over the mesh first"
                   if vp.vertices is not None else
                   "nothing shown: display the source mesh (double-click its node), select "
                   "vertices, then press Enter")
            return None
        vertex_mask = self.vertex_selection()
        ownership = self._ownership_of(plan, vertex_mask)
        covered = 0
        if ownership is not None and vertex_mask is not None:
            covered = int((vertex_mask & ownership.covered).sum())
        if plan.needs_target:
            try:
                choice = ms.target_candidates(doc.graph, plan)
            except ms.SetupError as exc:
                status(vp, str(exc))
                return None
            targets = [(c.node_id, c.label) for c in choice.candidates]
            source = f"{choice.source_name}  ({choice.vertex_count} vertices)"
            answer = self.ask(vp, int(ids.size), covered, ms.DEFAULT_K, self.element,
                              targets=targets, source=source)
        else:
            sibling = doc.graph.node(plan.sibling_id)
            answer = self.ask(vp, int(ids.size), covered, int(sibling.params["intermediate"]),
                              self.element)
        if answer is None:
            return None
        element = self.element
        if answer.skip_covered and covered and vertex_mask is not None:
            ids = np.flatnonzero(vertex_mask & ~ownership.covered)
            element = "vertices"
            if ids.size == 0:
                status(vp, "every selected vertex already has a curve")
                return None
        try:
            made = ms.add_base_curves(doc, plan, ids, element, answer.k, answer.target,
                                      answer.kind)
        except ms.SetupError as exc:
            status(vp, str(exc))
            return None
        self.created.append(made.curves_id)
        graph = doc.graph
        text = f"created {graph.node(made.curves_id).name}: {ids.size} {element}, K = {answer.k}"
        if made.new_morph:
            self.created_morphs.append(made.morph_id)
            text += f", feeding the new {graph.node(made.morph_id).name} (shown; Ctrl+Z undoes)"
        status(vp, text)
        self.clear()
        return made.curves_id

    def _ownership_of(self, plan: ms.CurvePlan, vertex_mask: np.ndarray | None
                      ) -> ms.CurveOwnership | None:
        """Which curves of the plan's morph already move the shown vertices: from the last
        result when it shows that morph, else evaluated (a morph downstream of the
        displayed mesh)."""
        if plan.morph_id is None or plan.needs_target or vertex_mask is None:
            return None
        if plan.morph_id == self.morph_id and self.ownership is not None:
            return self.ownership
        return ms.curve_ownership(self.viewport.document.graph, plan.morph_id,
                                  int(vertex_mask.shape[0]))


class GroupTool(_PickTool):
    """Select curve sets by touching their vertices; Enter groups them (module docs).

    Attributes:
        members: ids of the selected nodes feeding the morph's curves.
    """

    name = "group"
    label = "Group curves"
    shortcut = "G"
    help = "touch vertices to pick their curves (box B / paint P); Enter: group them"
    help_lines = (
        ("Click / drag", "pick the curves of the touched vertices (box B / paint P)"),
        ("Shift / Ctrl + drag", "add to / remove from the picked curves"),
        ("Ctrl+A", "pick every curve set seen"),
        ("Enter", "group the picked curves into a new Group node"),
        ("Esc", "clear"),
    )
    key_lines = ("B box  P paint  Shift add  Ctrl remove  Enter group  Esc clear",)

    def __init__(self) -> None:
        super().__init__()
        self.members: list[str] = []
        self.created: list[str] = []

    def _sync_size(self) -> None:
        if self.ownership is not None:
            self.members = [m for m in self.members if m in self.ownership.producers]
        else:
            self.members = []

    def hit(self, hits: np.ndarray, op: str) -> None:
        if self.ownership is None or hits.shape[0] != self.ownership.owner.shape[0]:
            return
        touched = self.ownership.members_at(hits)
        if op == "replace":
            chosen = set(touched)
        elif op == "add":
            chosen = set(self.members) | set(touched)
        else:
            chosen = set(self.members) - set(touched)
        self.members = [p for p in self.ownership.producers if p in chosen]

    def has_selection(self) -> bool:
        return bool(self.members)

    def clear(self) -> None:
        self.members = []
        self.recolor()

    def vertex_selection(self) -> np.ndarray | None:
        if self.ownership is None or not self.members:
            return None
        return self.ownership.vertices_of(self.members)

    def state_text(self) -> str:
        if self.ownership is None:
            return "Group curves: display a curve morph"
        vp = self.viewport
        names = [vp.document.graph.node(m).name for m in self.members
                 if vp is not None and vp.document.graph.has_node(m)]
        shown = ", ".join(names[:4]) + (" ..." if len(names) > 4 else "")
        return f"Group curves ({self.gesture}): {len(names)} picked" + (
            f": {shown}" if names else "")

    def menu_actions(self) -> list[tuple[str, Any]]:
        return [("Group picked", self.apply)]

    def apply(self) -> str | None:
        """Group the picked curve sets; returns the new Group's id."""
        vp = self.viewport
        if vp is None:
            return None
        if self.morph_id is None or self.ownership is None:
            status(vp, "display a morph.CurveMorph (or a node after one) to group curves")
            return None
        if not self.members:
            status(vp, "nothing picked: click or drag over vertices whose curves to group")
            return None
        own = self.ownership
        counts = [own.point_counts[own.producers.index(m)] for m in self.members]
        try:
            gid = ms.group_curves(vp.document, self.morph_id, self.members, counts)
        except ms.SetupError as exc:
            status(vp, str(exc))
            return None
        self.created.append(gid)
        node = vp.document.graph.node(gid)
        status(vp, f"created {node.name} ({node.params['mode']} mode) over "
                   f"{len(self.members)} curve sets")
        self.clear()
        return gid


register_tool(SelectTool.name, SelectTool.label, SelectTool.shortcut, SelectTool)
register_tool(GroupTool.name, GroupTool.label, GroupTool.shortcut, GroupTool)

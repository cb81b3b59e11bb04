"""A randomised soak: thousands of canvas actions, canvas and engine compared after each."""

from __future__ import annotations

import os
import random
import string
import threading
import time

import numpy as np
from _drive import state
from PySide6 import QtCore

from nodegraph_morph import registry
from nodegraph_morph.graph import Link

ACTIONS = 3000
MAX_NODES = 24
SEED = int(os.environ.get("NODEGRAPH_MORPH_SOAK_SEED", "20240606"))  # to replay another run


def _random_value(rng: random.Random, decl, current):
    kind = decl.kind
    if kind == "float":
        lo = decl.minimum if decl.minimum is not None else -5.0
        hi = decl.maximum if decl.maximum is not None else 5.0
        if rng.random() < 0.1:
            return hi + 1.0 if decl.maximum is not None else float("nan")  # refused
        return rng.uniform(lo, hi)
    if kind == "int":
        lo = int(decl.minimum) if decl.minimum is not None else -5
        hi = int(decl.maximum) if decl.maximum is not None else 5
        return rng.randint(lo, min(hi, lo + 20))
    if kind == "bool":
        return rng.random() < 0.5
    if kind == "enum":
        return rng.choice(decl.choices)
    if kind == "string":
        return "".join(rng.choices(string.ascii_letters, k=rng.randint(0, 6)))
    if kind == "path":
        return rng.choice(["", "missing.obj"])
    if kind == "vector":
        return tuple(rng.uniform(-1, 1) for _ in range(decl.length))
    if kind == "array" and isinstance(current, np.ndarray) and current.dtype.kind == "f":
        return current + rng.uniform(-0.1, 0.1) if current.size else current
    return decl.default if decl.default is not None else current


class Soak:
    def __init__(self, window, rng):
        self.w, self.rng = window, rng
        self.doc, self.canvas = window.document, window.canvas
        self.types = list(registry.all_types())
        self.guitest = [t for t in self.types if t.startswith("guitest.") and t != "guitest.Slow"]
        self.counts: dict[str, int] = {}

    @property
    def graph(self):
        return self.doc.graph

    def pick_node(self):
        nodes = self.graph.nodes
        return self.rng.choice(nodes) if nodes else None

    def create(self):
        pool = self.guitest if self.rng.random() < 0.7 else self.types
        type_name = self.rng.choice(pool)
        x, y = self.rng.uniform(-800, 800), self.rng.uniform(-600, 600)
        self.canvas.viewer.search_triggered.emit(type_name, (x, y))

    def connect(self):
        outs = [(n, p) for n in self.graph.nodes for p in n.type.outputs]
        ins = [(n, p) for n in self.graph.nodes for p in n.type.inputs]
        if not outs or not ins:
            return
        (src, out), (dst, inp) = self.rng.choice(outs), self.rng.choice(ins)
        out_item = self.canvas.port_item(src.id, out.name, True)
        in_item = self.canvas.port_item(dst.id, inp.name, False)
        disconnected = []
        if not inp.multi:  # the viewer lists the pipe a drop onto a full input replaces
            for link in self.graph.links_into(dst, inp.name):
                disconnected.append((in_item, self.canvas.port_item(link.src, link.src_port, True)))
        pair = (out_item, in_item) if self.rng.random() < 0.5 else (in_item, out_item)
        self.canvas.viewer.connection_changed.emit(disconnected, [pair])

    def disconnect(self):
        links = self.graph.links
        if not links:
            return
        link = self.rng.choice(links)
        items = (self.canvas.port_item(link.dst, link.dst_port, False),
                 self.canvas.port_item(link.src, link.src_port, True))
        if self.rng.random() < 0.5:
            self.canvas.viewer.connection_changed.emit([items], [])
        else:
            self.canvas.viewer.connection_sliced.emit([list(items)])

    def delete(self):
        nodes = self.graph.nodes
        if not nodes:
            return
        chosen = self.rng.sample(nodes, k=min(len(nodes), self.rng.randint(1, 3)))
        self.canvas.select([n.id for n in chosen])
        self.w.actions["delete"].trigger()

    def param(self):
        node = self.pick_node()
        if node is None or not node.type.params:
            return
        decl = self.rng.choice(node.type.params)
        value = _random_value(self.rng, decl, node.params[decl.name])
        if self.rng.random() < 0.5:
            self.canvas.select([node.id])
            self.w.properties._edited(decl.name, value, self.rng.random() < 0.5)
        else:
            self.doc.set_param(node.id, decl.name, value, merge=self.rng.random() < 0.5)

    def rename(self):
        node = self.pick_node()
        if node is None:
            return
        names = [n.name for n in self.graph.nodes] + ["bad name", "x" + str(self.rng.randint(0, 9))]
        canvas_id = self.canvas.canvas_node(node.id).id
        self.canvas.viewer.node_name_changed.emit(canvas_id, self.rng.choice(names))

    def move(self):
        node = self.pick_node()
        if node is None:
            return
        view = self.canvas.canvas_node(node.id).view
        previous = list(view.xy_pos)
        view.xy_pos = [previous[0] + self.rng.uniform(-50, 50),
                       previous[1] + self.rng.uniform(-50, 50)]
        self.canvas.viewer.moved_nodes.emit({view: previous})

    def copy_paste(self):
        nodes = self.graph.nodes
        if not nodes or len(nodes) > MAX_NODES - 3:
            return
        self.canvas.select([n.id for n in self.rng.sample(nodes, k=min(2, len(nodes)))])
        self.w.duplicate_selection()

    def display(self):
        node = self.pick_node()
        if node is not None:
            self.doc.set_display(node.id)

    def undo(self):
        self.w.actions["undo"].trigger()

    def redo(self):
        self.w.actions["redo"].trigger()

    def step(self):
        crowded = len(self.graph) >= MAX_NODES
        weights = {
            "create": 0 if crowded else 12, "connect": 16, "disconnect": 6,
            "delete": 8 if crowded else 4, "param": 14, "rename": 4, "move": 6,
            "copy_paste": 2, "display": 3, "undo": 12, "redo": 8,
        }
        name = self.rng.choices(list(weights), weights=list(weights.values()))[0]
        self.counts[name] = self.counts.get(name, 0) + 1
        getattr(self, name)()
        return name


def test_thousands_of_random_canvas_actions_keep_canvas_and_engine_in_agreement(make_window, qtbot):
    window = make_window(use_gl=False, threaded=True)
    soak = Soak(window, random.Random(SEED))
    refusals = []
    window.document.refused.connect(refusals.append)
    doc = window.document
    recorded = {}  # undo-stack index -> the graph seen there (the latest visit)
    for i in range(ACTIONS):
        depth = doc.undo_stack.index()
        name = soak.step()
        differences = window.canvas.differences(doc.graph)
        assert differences == [], f"after action {i} ({name}): {differences[:3]}"
        if i % 7 == 0 and doc.undo_stack.index() > depth and name not in ("undo", "redo"):
            doc.flush()
            after = state(doc.graph)   # every edit undoes and redoes exactly
            doc.undo()
            doc.redo()
            assert state(doc.graph) == after, f"action {i} ({name}) does not redo exactly"
        if i % 50 == 0:
            QtCore.QCoreApplication.processEvents()  # deliver evaluation results (error marks)
        index, count = doc.undo_stack.index(), doc.undo_stack.count()
        for k in [k for k in recorded if k > count or depth < k < index]:
            del recorded[k]         # steps dropped by a new branch, or passed without a look
        if doc.has_deferred_edit:   # it may still merge into the step on top
            recorded.pop(index, None)
        else:
            recorded[index] = state(doc.graph)
    assert all(count > 50 for count in soak.counts.values()), soak.counts
    assert refusals, "some random edits must have been refused"
    assert not [r for r in refusals if r.startswith(("undo/redo failed", "internal"))], \
        [r for r in refusals if r.startswith(("undo/redo failed", "internal"))][:3]

    # the whole history undoes to the empty graph and redoes to where it was
    doc.flush()
    final, top = state(doc.graph), doc.undo_stack.index()  # the soak may end on an undo
    while doc.undo_stack.canUndo():
        doc.undo()
    assert len(doc.graph) == 0 and window.canvas.differences(doc.graph) == []
    while doc.undo_stack.index() < top:
        doc.redo()
        index = doc.undo_stack.index()
        assert index not in recorded or state(doc.graph) == recorded[index], \
            f"redo to step {index} ({doc.undo_stack.text(index - 1)}) differs from the graph there"
    assert state(doc.graph) == final
    assert window.canvas.differences(doc.graph) == []
    qtbot.waitUntil(lambda: window.worker.idle, timeout=10000)
    QtCore.QCoreApplication.processEvents()
    assert all(isinstance(link, Link) for link in doc.graph.links)


class BusyEvaluation:
    """A thread that holds a lock for a few milliseconds on request, as an evaluation does."""

    def __init__(self, lock, seconds: float = 0.004) -> None:
        self.lock, self.seconds = lock, seconds
        self._go, self._held, self._idle = threading.Event(), threading.Event(), threading.Event()
        self._idle.set()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while True:
            self._go.wait()
            self._go.clear()
            with self.lock:
                self._held.set()
                time.sleep(self.seconds)
            self._held.clear()
            self._idle.set()

    def start(self) -> None:
        """Return once the lock is held (it is released by itself shortly after)."""
        self._idle.wait()
        self._idle.clear()
        self._go.set()
        self._held.wait()


def test_param_edits_made_while_an_evaluation_holds_the_graph_are_applied_in_order(make_window):
    """Edits deferred behind a busy evaluation land before any later command snapshots
    the graph, so the history still undoes to empty and redoes to the same graph."""
    for seed in range(2):
        window = make_window(use_gl=False, threaded=False)
        rng = random.Random(seed)
        soak = Soak(window, rng)
        doc = window.document
        busy = BusyEvaluation(doc.graph.lock)
        deferred = 0
        for _ in range(800):
            if rng.random() < 0.3:
                busy.start()
                soak.param()          # the graph is locked: the edit is usually deferred
                deferred += doc.has_deferred_edit
            else:
                soak.step()
            if rng.random() < 0.3:
                QtCore.QCoreApplication.processEvents()
            assert window.canvas.differences(doc.graph) == []
        assert deferred > 20, deferred
        doc.flush()
        final, top = state(doc.graph), doc.undo_stack.index()
        while doc.undo_stack.canUndo():
            doc.undo()
        assert len(doc.graph) == 0, seed
        while doc.undo_stack.index() < top:
            doc.redo()
        assert state(doc.graph) == final, seed

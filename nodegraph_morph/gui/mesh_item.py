"""The viewport's mesh: an OpenGL item that keeps the topology on the GPU.

Faces (the index buffer) and edges are uploaded when the topology changes;
on every re-evaluation only positions, normals and colours are written, into
buffers of unchanged size with ``glBufferSubData``. :attr:`MeshItem.uploads`
counts what was uploaded, by buffer (``"positions"``, ``"faces"``...; ``"<name>:alloc"``
counts the uploads that had to (re)allocate), so tests can check it.

Modes: ``shaded`` (lit triangles), ``wireframe`` (unique edges as lines) and
``points``. Colours are per vertex (feedback colours) or one surface colour.
GL resources belong to one context; if the widget gets a new context (it was
re-parented), they are rebuilt on the next paint.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from OpenGL import GL
from OpenGL.GL import shaders
from pyqtgraph.opengl import GLGraphicsItem
from PySide6 import QtGui

from nodegraph_morph.gui.colors import BASE_COLOR
from nodegraph_morph.gui.worker import Topology

__all__ = ["DISPLAY_MODES", "MeshItem"]

DISPLAY_MODES = ("shaded", "wireframe", "points")

VERTEX_SHADER = """
#version 120
uniform mat4 u_mvp;
uniform mat3 u_normal;
attribute vec3 a_position;
attribute vec3 a_normal;
attribute vec4 a_color;
varying vec3 v_normal;
varying vec4 v_color;
void main() {
    v_normal = u_normal * a_normal;
    v_color = a_color;
    gl_Position = u_mvp * vec4(a_position, 1.0);
}
"""

FRAGMENT_SHADER = """
#version 120
uniform float u_lit;
varying vec3 v_normal;
varying vec4 v_color;
void main() {
    vec3 n = normalize(v_normal);
    float d = abs(n.z);                       // headlight along the view axis, two-sided
    float light = 0.22 + 0.78 * d + 0.18 * pow(d, 24.0);
    gl_FragColor = vec4(v_color.rgb * mix(1.0, light, u_lit), v_color.a);
}
"""

BUFFERS = ("positions", "normals", "colors", "faces", "edges")


@dataclass
class _Resources:
    context: Any
    program: int
    buffers: dict[str, int]
    sizes: dict[str, int] = field(default_factory=dict)
    locations: dict[str, int] = field(default_factory=dict)


class MeshItem(GLGraphicsItem.GLGraphicsItem):
    """A triangle mesh drawn from GPU buffers; see the module docstring."""

    def __init__(self) -> None:
        super().__init__()
        self.setGLOptions("opaque")
        self.topology: Topology | None = None
        self.vertices: np.ndarray | None = None
        self.normals: np.ndarray | None = None
        self.colors: np.ndarray | None = None
        self.mode = "shaded"
        self.surface_color = BASE_COLOR
        self.wire_color = (0.80, 0.83, 0.88, 1.0)
        self.point_size = 3.0
        self.uploads: Counter[str] = Counter()
        self._dirty: set[str] = set()
        self._res: _Resources | None = None

    # -- data ------------------------------------------------------------------------------
    def set_mesh(self, topology: Topology, vertices: np.ndarray,
                 normals: np.ndarray | None = None, colors: np.ndarray | None = None) -> None:
        """Show new positions (V, 3) float32 (normals (V, 3), colours (V, 4) optional)."""
        if topology is not self.topology:
            if self.topology is None or topology.key != self.topology.key:
                self._dirty |= {"faces", "edges"}
            self.topology = topology
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        self.normals = None if normals is None else np.ascontiguousarray(normals, np.float32)
        self.colors = None if colors is None else np.ascontiguousarray(colors, np.float32)
        self._dirty |= {"positions", "normals", "colors"}
        self.update()

    def clear(self) -> None:
        self.topology = None
        self.vertices = self.normals = self.colors = None
        self.update()

    def set_mode(self, mode: str) -> None:
        if mode not in DISPLAY_MODES:
            raise ValueError(f"display mode must be one of {', '.join(DISPLAY_MODES)}")
        self.mode = mode
        self.update()

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self.vertices is None or len(self.vertices) == 0:
            return None
        return self.vertices.min(axis=0).astype(float), self.vertices.max(axis=0).astype(float)

    # -- GL --------------------------------------------------------------------------------
    def _resources(self) -> _Resources:
        ctx = QtGui.QOpenGLContext.currentContext()
        if self._res is not None and self._res.context is ctx:
            return self._res
        program = shaders.compileProgram(
            shaders.compileShader(VERTEX_SHADER, GL.GL_VERTEX_SHADER),
            shaders.compileShader(FRAGMENT_SHADER, GL.GL_FRAGMENT_SHADER),
            validate=False,
        )
        GL.glBindAttribLocation(program, 0, "a_position")
        GL.glLinkProgram(program)
        ids = GL.glGenBuffers(len(BUFFERS))
        res = _Resources(ctx, program, dict(zip(BUFFERS, np.atleast_1d(ids).tolist(), strict=True)))
        for name in ("a_position", "a_normal", "a_color"):
            res.locations[name] = GL.glGetAttribLocation(program, name)
        for name in ("u_mvp", "u_normal", "u_lit"):
            res.locations[name] = GL.glGetUniformLocation(program, name)
        self._res = res
        self._dirty |= set(BUFFERS)
        return res

    def _upload(self, res: _Resources, name: str, array: np.ndarray | None) -> None:
        if array is None:
            return
        target = GL.GL_ELEMENT_ARRAY_BUFFER if name in ("faces", "edges") else GL.GL_ARRAY_BUFFER
        data = np.ascontiguousarray(array)
        GL.glBindBuffer(target, res.buffers[name])
        if res.sizes.get(name) == data.nbytes:
            GL.glBufferSubData(target, 0, data.nbytes, data)
        else:
            static = target == GL.GL_ELEMENT_ARRAY_BUFFER
            usage = GL.GL_STATIC_DRAW if static else GL.GL_DYNAMIC_DRAW
            GL.glBufferData(target, data.nbytes, data, usage)
            res.sizes[name] = data.nbytes
            self.uploads[name + ":alloc"] += 1
        GL.glBindBuffer(target, 0)
        self.uploads[name] += 1

    def paint(self) -> None:
        if self.vertices is None or self.topology is None:
            return
        self.setupGLState()
        res = self._resources()
        arrays = {
            "positions": self.vertices, "normals": self.normals, "colors": self.colors,
            "faces": self.topology.faces, "edges": self.topology.edges,
        }
        for name in [n for n in BUFFERS if n in self._dirty]:
            self._upload(res, name, arrays[name])
        self._dirty.clear()

        mvp = np.array(self.mvpMatrix().data(), dtype=np.float32)
        normal = np.array(self.modelViewMatrix().normalMatrix().data(), dtype=np.float32)
        loc = res.locations
        GL.glUseProgram(res.program)
        try:
            GL.glUniformMatrix4fv(loc["u_mvp"], 1, False, mvp)
            GL.glUniformMatrix3fv(loc["u_normal"], 1, False, normal)
            lit = self.mode == "shaded" and self.normals is not None
            GL.glUniform1f(loc["u_lit"], 1.0 if lit else 0.0)
            enabled = [self._attribute(res, "a_position", "positions", 3)]
            if self.normals is not None and loc["a_normal"] >= 0:
                enabled.append(self._attribute(res, "a_normal", "normals", 3))
            elif loc["a_normal"] >= 0:
                GL.glVertexAttrib3f(loc["a_normal"], 0.0, 0.0, 1.0)
            if self.colors is not None and loc["a_color"] >= 0:
                enabled.append(self._attribute(res, "a_color", "colors", 4))
            elif loc["a_color"] >= 0:
                color = self.wire_color if self.mode == "wireframe" else self.surface_color
                GL.glVertexAttrib4f(loc["a_color"], *color)
            self._draw(res)
            for index in enabled:
                GL.glDisableVertexAttribArray(index)
        finally:
            GL.glUseProgram(0)

    def _attribute(self, res: _Resources, attr: str, buffer: str, size: int) -> int:
        index = res.locations[attr]
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, res.buffers[buffer])
        GL.glVertexAttribPointer(index, size, GL.GL_FLOAT, False, 0, None)
        GL.glEnableVertexAttribArray(index)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        return index

    def _draw(self, res: _Resources) -> None:
        topo = self.topology
        if self.mode == "points":
            GL.glPointSize(self.point_size)
            GL.glDrawArrays(GL.GL_POINTS, 0, len(self.vertices))
            return
        if self.mode == "wireframe":
            GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, res.buffers["edges"])
            GL.glDrawElements(GL.GL_LINES, topo.edges.size, GL.GL_UNSIGNED_INT, None)
        else:
            GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, res.buffers["faces"])
            GL.glDrawElements(GL.GL_TRIANGLES, topo.faces.size, GL.GL_UNSIGNED_INT, None)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)

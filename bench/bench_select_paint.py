"""Viewport selection and timing-brush math on a 50k-vertex mesh (no display needed).

``python -m bench select_paint`` (``--quick``: 10k vertices). Figures, each
beside the baseline of projecting the vertices once (``Camera.project``, the
least any screen-space tool does per gesture):

* *box select*: project every vertex, test the box, test visibility against a
  1200 x 800 depth buffer (with the 3 x 3 neighbourhood max filter) - what a box
  release costs after the depth read-back;
* *paint dab*: one brush dab (screen distances of every vertex, smooth falloff,
  ``add``) and one ``smooth`` dab (neighbour means of the dab's rows);
* *stroke*: 40 dabs along a 400-pixel path, as one mouse move of a fast stroke
  (the vertices near the move are found once, then each dab tests only those).

The depth read-back itself (``glReadPixels`` of the frame) is not included: it
needs a GL context; under Xvfb with Mesa it takes about as long as one frame.
"""

from __future__ import annotations

import numpy as np

from bench._util import best_ms, report, section
from nodegraph_morph.gui import brush
from nodegraph_morph.gui.camera import Camera
from nodegraph_morph.gui.screen_select import rect_mask, visible_mask


def _sphere(n_side: int) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of about n_side**2 vertices, with its triangles."""
    theta = np.linspace(0.05, np.pi - 0.05, n_side)
    phi = np.linspace(0.0, 2.0 * np.pi, n_side, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.column_stack([np.sin(t).ravel() * np.cos(p).ravel(), np.cos(t).ravel(),
                         np.sin(t).ravel() * np.sin(p).ravel()])
    i, j = np.meshgrid(np.arange(n_side - 1), np.arange(n_side), indexing="ij")
    a = (i * n_side + j).ravel()
    b = (i * n_side + (j + 1) % n_side).ravel()
    c = a + n_side
    d = b + n_side
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([b, d, c])])
    return v, faces


def _depth_buffer(camera: Camera, v: np.ndarray) -> np.ndarray:
    """A depth buffer with the nearest vertex depth per pixel (a stand-in for GL's)."""
    px, ndc = camera.project(v)
    buf = np.full((camera.height, camera.width), np.inf)
    col = np.clip(px[:, 0].astype(int), 0, camera.width - 1)
    row = np.clip(px[:, 1].astype(int), 0, camera.height - 1)
    np.minimum.at(buf, (row, col), ndc)
    return buf


def run(quick: bool = False) -> None:
    side = 100 if quick else 224
    v, faces = _sphere(side)
    section(f"viewport select / timing brush, {len(v)} vertices")
    cam = Camera(distance=3.0, width=1200, height=800)
    buf = _depth_buffer(cam, v)
    near, far = cam.clip_planes()

    def project() -> None:
        cam.project(v)

    def box() -> None:
        px, ndc = cam.project(v)
        inside = rect_mask(px, (300, 200), (900, 600))
        visible_mask(px, ndc, buf, near, far, True, 0.01) & inside

    base = best_ms(project)
    report("box select (project, box, depth test)", best_ms(box), base, "project")

    px, _ = cam.project(v)
    field = np.zeros(len(v))
    visible = np.ones(len(v), dtype=bool)
    op = brush.neighbour_mean_operator(faces, len(v))

    def dab_add() -> None:
        rows, w = brush.screen_dab(px, (600.0, 400.0), 40.0, visible)
        brush.apply_dab(field, rows, w, "add", 0.01)

    def dab_smooth() -> None:
        rows, w = brush.screen_dab(px, (600.0, 400.0), 40.0, visible)
        brush.apply_dab(field, rows, w, "smooth", 0.5, op)

    report("paint dab, add (radius 40 px)", best_ms(dab_add), base, "project")
    report("paint dab, smooth (radius 40 px)", best_ms(dab_smooth), base, "project")
    centres, _ = brush.dab_centres(np.array([400.0, 400.0]), np.array([800.0, 400.0]), 10.0)

    def stroke() -> None:  # as the paint tool does: only the vertices near the move
        lo, hi = centres.min(axis=0) - 40.0, centres.max(axis=0) + 40.0
        near = np.flatnonzero(visible & (px >= lo).all(axis=1) & (px <= hi).all(axis=1))
        for c in centres:
            local, w = brush.screen_dab(px[near], (c[0], c[1]), 40.0)
            brush.apply_dab(field, near[local], w, "add", 0.01)

    report(f"stroke of {len(centres)} dabs", best_ms(stroke, repeat=3), base, "project")

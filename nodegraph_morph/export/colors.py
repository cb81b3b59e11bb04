"""Per-vertex colours from mesh attributes (feedback attributes, or a ``color`` array).

The mapping follows the attribute's kind, so every feedback attribute of a morph
can be shown without configuration:

* ``(V, 3)`` or ``(V, 4)`` floats: taken as RGB(A) in [0, 1] (clipped; alpha dropped);
* ``(V,)`` bool (``covered``, ``roi``): orange where true, grey where false;
* ``(V,)`` integers (``group_id_<level>``): one distinct hue per id, grey for ids < 0;
* ``(V,)`` floats (``timing_start``, ``bound_u``): a blue-white-red ramp over the
  frame's minimum to maximum (a constant attribute is blue).
"""

from __future__ import annotations

import numpy as np

from nodegraph_morph.export.errors import BakeError
from nodegraph_morph.types import Mesh

__all__ = ["FALSE_COLOR", "TRUE_COLOR", "attribute_colors", "attribute_values"]

TRUE_COLOR = np.array([1.0, 0.55, 0.1], dtype=np.float32)
FALSE_COLOR = np.array([0.5, 0.5, 0.5], dtype=np.float32)
_RAMP = np.array([[0.23, 0.30, 0.75], [0.87, 0.87, 0.87], [0.71, 0.02, 0.15]], dtype=np.float64)
_GOLDEN = 0.6180339887498949


def attribute_values(mesh: Mesh, name: str, frame: float) -> np.ndarray:
    """The attribute ``name`` of ``mesh``; :class:`BakeError` naming the frame if it is missing."""
    values = mesh.attributes.get(name)
    if values is None:
        known = ", ".join(sorted(mesh.attributes)) or "none"
        raise BakeError(
            f"frame {frame:g}: the mesh has no attribute '{name}' to colour by "
            f"(attributes: {known})",
            frame,
        )
    return values


def _hsv_to_rgb(h: np.ndarray, s: float, v: float) -> np.ndarray:
    """(N,) hues in [0, 1) at one saturation and value -> (N, 3) RGB."""
    k = (np.array([5.0, 3.0, 1.0]) + h[:, None] * 6.0) % 6.0
    return v - v * s * np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)


def attribute_colors(values: np.ndarray, name: str = "attribute") -> np.ndarray:
    """(V, 3) float32 RGB in [0, 1] for one attribute array (see the module docstring)."""
    a = np.asarray(values)
    if a.ndim == 2 and a.shape[1] in (3, 4) and a.dtype.kind in "fiu":
        return np.clip(a[:, :3], 0.0, 1.0).astype(np.float32)
    if a.ndim != 1:
        raise BakeError(
            f"attribute '{name}' has shape {a.shape}: colours need (V,), (V, 3) or (V, 4)"
        )
    if a.dtype.kind == "b":
        return np.where(a[:, None], TRUE_COLOR, FALSE_COLOR).astype(np.float32)
    if a.dtype.kind in "iu":
        hue = (a.astype(np.float64) * _GOLDEN) % 1.0
        rgb = _hsv_to_rgb(hue, 0.65, 0.95)
        rgb[a < 0] = FALSE_COLOR
        return rgb.astype(np.float32)
    if a.dtype.kind == "f":
        lo, hi = (float(a.min()), float(a.max())) if a.size else (0.0, 0.0)
        t = (a - lo) / (hi - lo) if hi > lo else np.zeros(a.shape)
        t = np.nan_to_num(np.asarray(t, dtype=np.float64), nan=0.0) * 2.0
        i = np.minimum(t.astype(np.int64), 1)
        f = (t - i)[:, None]
        return ((1.0 - f) * _RAMP[i] + f * _RAMP[i + 1]).astype(np.float32)
    raise BakeError(f"attribute '{name}' has dtype {a.dtype}: cannot map it to colours")

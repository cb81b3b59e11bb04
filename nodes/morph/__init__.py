"""Curve-controlled morph nodes: base curves, groups, timing maps, the morph, blend overlay.

Every vertex of a source mesh travels to its counterpart on a target mesh along
its own curve (``morph.BaseCurves``), shaped by a hierarchy of group curves
(``morph.Group``), on its own timing (``morph.TimingMap``); ``morph.CurveMorph``
evaluates the curves at the current frame and ``morph.BlendOverlay`` adds
blend-shape detail on top. See each module for the node's contract.
"""

from nodes.morph import (  # noqa: F401  (importing registers the types)
    base_curves,
    blend_overlay,
    curve_morph,
    group,
    timing_map,
)

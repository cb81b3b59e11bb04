"""The built-in node types of nodegraph-morph, one module per family.

Loaded through the ``nodegraph_morph.nodes`` entry point like any plug-in.
"""

from nodes import (
    mesh,  # noqa: F401  (importing registers the types)
    morph,  # noqa: F401
    sketch,  # noqa: F401
)

"""The graph editor: node canvas, 3D viewport, properties panel and timeline.

This package is the only part of nodegraph-morph that imports Qt. Start it with
``nodegraph-morph edit [GRAPH]`` or :func:`nodegraph_morph.gui.app.run_editor`.

Module map:

``document``     the open graph, its file path and the one undo stack
``commands``     undoable edits; each calls the engine first
``canvas``       the NodeGraphQt view of the engine graph, rebuilt by diffing
``clipboard``    copy and paste of nodes as graph-file JSON
``properties``   the panel of param widgets for the selected node
``worker``       evaluation thread with latest-wins coalescing
``camera``       view and projection maths, pixel <-> world
``mesh_item``    the OpenGL mesh item (index buffer kept, positions re-uploaded)
``viewport``     the 3D view, display modes, tools, legend
``tools``        the viewport tool interface for interactive tools
``colors``       port colours and per-vertex feedback colour maps
``timeline``     frame slider, playback, timing readout
``files``        recent files, autosave sidecars and recovery
``main_window``  the window that ties it all together
``app``          ``run_editor`` (the ``edit`` command)
"""

from nodegraph_morph.gui import _pyside_fix

_pyside_fix.apply()  # before any Qt signal is connected; see the module

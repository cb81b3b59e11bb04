"""The node-type registry.

A node type registers once under its stable ``type_name`` with :func:`register`
(usable as a class decorator). Packages of node types, the built-in ``nodes``
package among them, are found through the entry-point group
``nodegraph_morph.nodes``: each entry point names a module (imported, its
decorators register its types) or a callable returning node-type classes. The
engine itself knows no node type.

A third-party package declares, in its ``pyproject.toml``::

    [project.entry-points."nodegraph_morph.nodes"]
    mystudio = "mystudio_nodes"
"""

from __future__ import annotations

import re
import threading
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, TypeVar

from nodegraph_morph.errors import UnknownNodeTypeError

if TYPE_CHECKING:
    from nodegraph_morph.node import NodeType

__all__ = [
    "ENTRY_POINT_GROUP",
    "all_types",
    "get",
    "load_plugins",
    "plugin_errors",
    "register",
    "unregister",
]

ENTRY_POINT_GROUP = "nodegraph_morph.nodes"
TYPE_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)+$")

_types: dict[str, type[NodeType]] = {}
_plugin_errors: dict[str, str] = {}
_loaded = False
_lock = threading.RLock()

T = TypeVar("T", bound="type[NodeType]")


def register(cls: T) -> T:
    """Register a node type class under its ``type_name``; return the class."""
    from nodegraph_morph.node import NodeType

    if not (isinstance(cls, type) and issubclass(cls, NodeType)):
        raise TypeError(f"{cls!r} is not a NodeType subclass")
    name = cls.type_name
    if not TYPE_NAME_RE.match(name or ""):
        raise TypeError(f"{cls.__name__}: type_name {name!r} must look like 'family.Name'")
    _check_declaration(cls)
    with _lock:
        existing = _types.get(name)
        if existing is not None and existing is not cls and (
            existing.__module__ != cls.__module__ or existing.__qualname__ != cls.__qualname__
        ):
            raise TypeError(
                f"node type '{name}' is already registered by "
                f"{existing.__module__}.{existing.__qualname__}"
            )
        _types[name] = cls
    return cls


def _check_declaration(cls: type[NodeType]) -> None:
    for kind, decls in (("input", cls.inputs), ("output", cls.outputs), ("param", cls.params)):
        names = [d.name for d in decls]
        dupes = {n for n in names if names.count(n) > 1}
        if dupes:
            raise TypeError(f"{cls.type_name}: duplicate {kind} name(s) {sorted(dupes)}")


def unregister(type_name: str) -> None:
    """Remove a node type (for tests and plug-in reloads)."""
    with _lock:
        _types.pop(type_name, None)


def load_plugins(force: bool = False) -> None:
    """Import every package registered in the ``nodegraph_morph.nodes`` entry-point group.

    A plug-in that fails to import is recorded in :func:`plugin_errors` and skipped.
    """
    global _loaded
    with _lock:
        if _loaded and not force:
            return
        _loaded = True
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            try:
                obj = ep.load()
                if callable(obj) and not isinstance(obj, type):
                    for cls in obj() or ():
                        register(cls)
                elif isinstance(obj, type):
                    register(obj)
            except Exception as exc:  # a broken plug-in must not break the engine
                _plugin_errors[ep.name] = f"{type(exc).__name__}: {exc}"


def plugin_errors() -> dict[str, str]:
    """Plug-ins that failed to load: entry-point name -> error message."""
    load_plugins()
    return dict(_plugin_errors)


def get(type_name: str) -> type[NodeType]:
    """The node type registered as ``type_name``; :class:`UnknownNodeTypeError` if none."""
    load_plugins()
    try:
        return _types[type_name]
    except KeyError:
        close = sorted(t for t in _types if t.lower().endswith(type_name.lower().split(".")[-1]))
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UnknownNodeTypeError(f"unknown node type '{type_name}'{hint}") from None


def all_types() -> dict[str, type[NodeType]]:
    """Every registered node type, by type name, sorted."""
    load_plugins()
    return dict(sorted(_types.items()))

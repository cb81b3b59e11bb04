"""Exceptions raised by the engine, each naming what is at fault."""

from __future__ import annotations

__all__ = [
    "ConnectError",
    "CycleError",
    "GraphError",
    "GraphFileError",
    "MeshFileError",
    "NodeComputeError",
    "NodegraphError",
    "ParamError",
    "UnknownNodeTypeError",
]


class NodegraphError(Exception):
    """Base class of every error the engine raises on purpose."""


class GraphError(NodegraphError):
    """An edit of the graph was refused (unknown node, bad name, ...)."""


class ConnectError(GraphError):
    """A connection was refused: unknown port, type mismatch, occupied input."""


class CycleError(ConnectError):
    """A connection would close a cycle; ``cycle`` lists the node names on it."""

    def __init__(self, message: str, cycle: list[str]) -> None:
        super().__init__(message)
        self.cycle = cycle


class ParamError(GraphError):
    """A parameter value was refused (wrong type, out of range, unknown name)."""


class UnknownNodeTypeError(GraphError):
    """No node type is registered under the requested type name."""


class NodeComputeError(NodegraphError):
    """A node's compute failed; ``node_name`` names the node."""

    def __init__(self, node_name: str, message: str) -> None:
        super().__init__(f"node '{node_name}': {message}")
        self.node_name = node_name
        self.reason = message


class GraphFileError(NodegraphError):
    """A graph file could not be read or written; ``json_path`` locates the fault."""

    def __init__(self, message: str, json_path: str = "", file: str = "") -> None:
        where = ""
        if file:
            where += f"{file}: "
        if json_path:
            where += f"at {json_path}: "
        super().__init__(where + message)
        self.json_path = json_path
        self.file = file
        self.reason = message


class MeshFileError(NodegraphError):
    """A mesh file is missing, unreadable, empty or not a triangle mesh."""

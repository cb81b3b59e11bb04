"""The bake error: one line naming the frame, node, file or option at fault."""

from __future__ import annotations

from nodegraph_morph.errors import NodegraphError

__all__ = ["BakeError"]


class BakeError(NodegraphError):
    """A bake was refused or failed.

    Attributes:
        frame: the frame that failed, when one did (``None`` for a bad option).
    """

    def __init__(self, message: str, frame: float | None = None) -> None:
        super().__init__(message)
        self.frame = frame

    def __reduce__(self):  # survives pickling from worker processes and Dask tasks
        return (type(self), (str(self), self.frame))

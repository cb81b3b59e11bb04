"""Which rows of a value changed since a consumer last saw it.

A :class:`Changes` is either *all rows* or a sorted array of unique row indices
(possibly empty). Rows are the rows of the value's primary per-element array:
vertex indices for a :class:`~nodegraph_morph.types.Mesh`, a
:class:`~nodegraph_morph.types.Timing` or a
:class:`~nodegraph_morph.types.Selection`; curve indices for a
:class:`~nodegraph_morph.types.CurveSet`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

__all__ = ["Changes"]


class Changes:
    """All rows, or an index array of the rows that changed.

    Build with :meth:`all`, :meth:`none` or :meth:`rows`; combine with ``|``.
    ``Changes`` values are immutable.
    """

    __slots__ = ("_rows",)

    def __init__(self, rows: np.ndarray | None) -> None:
        # ``None`` means all rows; otherwise a sorted unique read-only int64 array.
        self._rows = rows

    # -- constructors ---------------------------------------------------------------
    @classmethod
    def all(cls) -> Changes:
        """Every row changed (or the row count itself changed)."""
        return _ALL

    @classmethod
    def none(cls) -> Changes:
        """No row changed."""
        return _NONE

    @classmethod
    def rows(cls, indices: Iterable[int] | np.ndarray, *, assume_unique: bool = False,
             owned: bool = False) -> Changes:
        """The given row indices changed.

        ``indices`` is any integer array-like; it is sorted and de-duplicated
        unless ``assume_unique`` promises it already is sorted and unique.
        ``owned`` (with ``assume_unique``) hands over an int64 array nobody else
        holds: it is kept (made read-only) instead of copied.
        """
        arr = np.asarray(indices, dtype=np.int64)
        if arr.ndim != 1:
            arr = arr.ravel()
        if arr.size == 0:
            return _NONE
        if not assume_unique:
            arr = np.unique(arr)
        elif not (owned and arr.base is None and arr is indices):
            arr = arr.copy()
        arr.flags.writeable = False
        return cls(arr)

    @classmethod
    def from_mask(cls, mask: np.ndarray) -> Changes:
        """Rows where the boolean ``mask`` (N,) is true."""
        return cls.rows(np.flatnonzero(mask), assume_unique=True)

    # -- queries --------------------------------------------------------------------
    @property
    def is_all(self) -> bool:
        return self._rows is None

    @property
    def is_none(self) -> bool:
        return self._rows is not None and self._rows.size == 0

    @property
    def indices(self) -> np.ndarray:
        """Sorted unique row indices (int64). Raises ``ValueError`` for :meth:`all`."""
        if self._rows is None:
            raise ValueError("Changes.all() has no index array; use resolve(count)")
        return self._rows

    def resolve(self, count: int) -> np.ndarray:
        """Row indices for a value with ``count`` rows (``arange(count)`` for all)."""
        if self._rows is None:
            return np.arange(count, dtype=np.int64)
        return self._rows

    def count(self, total: int) -> int:
        """Number of changed rows in a value with ``total`` rows."""
        return total if self._rows is None else int(self._rows.size)

    def __or__(self, other: Changes) -> Changes:
        if self._rows is None or other._rows is None:
            return _ALL
        if self._rows.size == 0:
            return other
        if other._rows.size == 0:
            return self
        return Changes.rows(np.union1d(self._rows, other._rows), assume_unique=True)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Changes):
            return NotImplemented
        if self._rows is None or other._rows is None:
            return self._rows is None and other._rows is None
        return bool(np.array_equal(self._rows, other._rows))

    def __hash__(self) -> int:  # pragma: no cover - rarely hashed
        return hash(None if self._rows is None else self._rows.tobytes())

    def __repr__(self) -> str:
        if self._rows is None:
            return "Changes.all()"
        if self._rows.size <= 8:
            return f"Changes.rows({self._rows.tolist()})"
        return f"Changes.rows(<{self._rows.size} rows>)"


_ALL = Changes(None)
_empty = np.zeros(0, dtype=np.int64)
_empty.flags.writeable = False
_NONE = Changes(_empty)

"""Which rows of a value changed since a consumer last saw it.

A :class:`Changes` is either *all rows* or a sorted array of unique row indices
(possibly empty); a contiguous run of rows can be given as a span, whose index
array is made only when someone asks for it. Rows are the rows of the value's
primary per-element array: vertex indices for a :class:`~nodegraph_morph.types.Mesh`, a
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

    Build with :meth:`all`, :meth:`none`, :meth:`rows` or :meth:`span`; combine
    with ``|``. ``Changes`` values are immutable.
    """

    __slots__ = ("_rows", "_span")

    def __init__(self, rows: np.ndarray | None, span: tuple[int, int] | None = None) -> None:
        # ``None`` (and no span) means all rows; otherwise a sorted unique read-only
        # int64 array, or ``span = (start, stop)`` (not empty) with the array made on demand.
        self._rows = rows
        self._span = span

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
    def span(cls, start: int, stop: int) -> Changes:
        """Rows ``start`` to ``stop - 1`` changed (no index array is made until asked for)."""
        start, stop = int(start), int(stop)
        if stop <= start:
            return _NONE
        return cls(None, (start, stop))

    @classmethod
    def from_mask(cls, mask: np.ndarray) -> Changes:
        """Rows where the boolean ``mask`` (N,) is true."""
        return cls.rows(np.flatnonzero(mask), assume_unique=True)

    # -- queries --------------------------------------------------------------------
    @property
    def is_all(self) -> bool:
        return self._rows is None and self._span is None

    @property
    def is_none(self) -> bool:
        return self._rows is not None and self._rows.size == 0

    @property
    def bounds(self) -> tuple[int, int] | None:
        """``(start, stop)`` of a span (see :meth:`span`), else ``None``."""
        return self._span

    @property
    def indices(self) -> np.ndarray:
        """Sorted unique row indices (int64). Raises ``ValueError`` for :meth:`all`."""
        if self._rows is None:
            if self._span is None:
                raise ValueError("Changes.all() has no index array; use resolve(count)")
            rows = np.arange(*self._span, dtype=np.int64)
            rows.flags.writeable = False
            self._rows = rows
        return self._rows

    def resolve(self, count: int) -> np.ndarray:
        """Row indices for a value with ``count`` rows (``arange(count)`` for all)."""
        if self.is_all:
            return np.arange(count, dtype=np.int64)
        return self.indices

    def count(self, total: int) -> int:
        """Number of changed rows in a value with ``total`` rows."""
        if self._span is not None:
            return self._span[1] - self._span[0]
        return total if self._rows is None else int(self._rows.size)

    def __or__(self, other: Changes) -> Changes:
        if self.is_all or other.is_all:
            return _ALL
        if self.is_none:
            return other
        if other.is_none:
            return self
        if self._span is not None and other._span is not None:
            (a, b), (c, d) = self._span, other._span
            if a <= d and c <= b:  # overlapping or touching: one span
                return Changes.span(min(a, c), max(b, d))
        return Changes.rows(np.union1d(self.indices, other.indices), assume_unique=True)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Changes):
            return NotImplemented
        if self.is_all or other.is_all:
            return self.is_all and other.is_all
        return bool(np.array_equal(self.indices, other.indices))

    def __hash__(self) -> int:  # pragma: no cover - rarely hashed
        return hash(None if self.is_all else self.indices.tobytes())

    def __repr__(self) -> str:
        if self.is_all:
            return "Changes.all()"
        if self._span is not None:
            return f"Changes.span({self._span[0]}, {self._span[1]})"
        if self._rows.size <= 8:
            return f"Changes.rows({self._rows.tolist()})"
        return f"Changes.rows(<{self._rows.size} rows>)"


_ALL = Changes(None)
_empty = np.zeros(0, dtype=np.int64)
_empty.flags.writeable = False
_NONE = Changes(_empty)

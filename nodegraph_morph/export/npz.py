"""Deterministic ``.npz`` writing: the same arrays give the same bytes.

``numpy.savez`` stamps every zip member with the current time, so two bakes of
the same frames differ byte for byte. :class:`NpzWriter` writes members with a
fixed timestamp, uncompressed (``np.load`` reads them like any ``.npz``), and can
stream a large array in pieces (a point cache, frame after frame) without
holding it in memory.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import IO

import numpy as np

__all__ = ["NpzWriter", "npz_bytes"]

_EPOCH = (1980, 1, 1, 0, 0, 0)  # the earliest date a zip member can carry


class NpzWriter:
    """Write named arrays into a zip archive on an open binary file."""

    def __init__(self, fileobj: IO[bytes]) -> None:
        self._zip = zipfile.ZipFile(fileobj, "w", compression=zipfile.ZIP_STORED, allowZip64=True)

    def _member(self, name: str) -> zipfile.ZipInfo:
        info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
        info.compress_type = zipfile.ZIP_STORED
        info.external_attr = 0o644 << 16
        return info

    def add(self, name: str, array: np.ndarray) -> None:
        """Store ``array`` as member ``name.npy``."""
        arr = np.asanyarray(array)
        with self._zip.open(self._member(name), "w", force_zip64=True) as f:
            np.lib.format.write_array(f, arr, allow_pickle=False)

    @contextmanager
    def stream(self, name: str, shape: tuple[int, ...], dtype: np.dtype) -> Iterator[IO[bytes]]:
        """Open member ``name.npy`` of ``shape`` and ``dtype``; write its C-order bytes in pieces.

        The caller must write exactly ``prod(shape) * itemsize`` bytes.
        """
        dt = np.dtype(dtype)
        header = {
            "descr": np.lib.format.dtype_to_descr(dt),
            "fortran_order": False,
            "shape": tuple(int(s) for s in shape),
        }
        with self._zip.open(self._member(name), "w", force_zip64=True) as f:
            np.lib.format.write_array_header_1_0(f, header)
            yield f

    def close(self) -> None:
        self._zip.close()


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """The deterministic ``.npz`` bytes of ``arrays`` (members in the mapping's order)."""
    buf = io.BytesIO()
    writer = NpzWriter(buf)
    for name, arr in arrays.items():
        writer.add(name, arr)
    writer.close()
    return buf.getvalue()

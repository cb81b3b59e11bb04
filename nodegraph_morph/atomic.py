"""Atomic file writes: write beside the target, flush, fsync, rename over it.

A reader (or a crash) sees either the old file or the complete new one, never a
truncated file.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_open", "atomic_write_bytes", "temporary_path"]


def temporary_path(path: str | os.PathLike[str]) -> Path:
    """The hidden sibling a write to ``path`` goes through (unique per process)."""
    p = Path(path)
    return p.with_name(f".{p.name}.{os.getpid()}.tmp")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike[str]) -> None:
    """Delete temporaries of ``path`` left by processes that died mid-write."""
    p = Path(path)
    for tmp in p.parent.glob(f".{p.name}.*.tmp"):
        pid_text = tmp.name[len(p.name) + 2 : -len(".tmp")]
        if pid_text.isdigit() and int(pid_text) != os.getpid() and not _pid_alive(int(pid_text)):
            with contextlib.suppress(OSError):
                tmp.unlink()


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO]:
    """Open a temporary sibling of ``path`` for writing; rename it over ``path`` on success.

    If the block raises, the temporary file is removed and ``path`` is untouched.
    ``mode`` must be a write mode (``"wb"`` or ``"w"``).
    """
    if "w" not in mode:
        raise ValueError("atomic_open needs a write mode")
    target = Path(path)
    remove_stale_temporaries(target)
    tmp = temporary_path(target)
    kwargs = {} if "b" in mode else {"encoding": "utf-8", "newline": "\n"}
    f = open(tmp, mode, **kwargs)  # noqa: SIM115 - closed below in every case
    try:
        yield f
        f.flush()
        os.fsync(f.fileno())
        f.close()
        os.replace(tmp, target)
        _fsync_dir(target.parent)
    except BaseException:
        f.close()
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as f:
        f.write(data)

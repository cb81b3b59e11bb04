"""Work around a reference-count bug of PySide6 on CPython < 3.12.

Measured with PySide6 6.12 on CPython 3.11: every delivery of a Qt signal to a
Python callable (a slot, a lambda, a ``QTimer.singleShot`` callback) releases one
reference to ``None`` that it never took, and deliveries queued from another
thread do the same to ``True``/``False``. CPython 3.12 made these singletons
immortal, which hides the bug there; on 3.11 their count reaches zero after a few
thousand signals and the interpreter aborts ("deallocating None"). Any PySide6
application is affected, not only this editor.

:func:`apply` gives the singletons a reference count they cannot exhaust (2**40
extra references: what "immortal" means in 3.12). It does nothing on 3.12+ or on
debug builds of CPython (whose object header differs). The editor package
applies it on import, before any signal is connected.
"""

from __future__ import annotations

import ctypes
import sys

__all__ = ["apply", "needed"]

EXTRA_REFERENCES = 1 << 40
_applied = False


def needed() -> bool:
    """Whether this interpreter needs the fix (non-debug CPython older than 3.12)."""
    return (
        sys.implementation.name == "cpython"
        and sys.version_info < (3, 12)
        and not hasattr(sys, "gettotalrefcount")
    )


def apply() -> bool:
    """Make ``None``, ``True``, ``False`` (and ``...``, ``NotImplemented``) effectively
    immortal; return whether anything was done. Idempotent."""
    global _applied
    if _applied or not needed():
        return False
    for obj in (None, True, False, Ellipsis, NotImplemented):
        # ob_refcnt is the first field of every object in a release build of CPython.
        ctypes.c_ssize_t.from_address(id(obj)).value += EXTRA_REFERENCES
    _applied = True
    return True

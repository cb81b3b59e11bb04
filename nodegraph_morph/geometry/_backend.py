"""Optional numba acceleration for the curve kernels.

Every compiled kernel in :mod:`nodegraph_morph.geometry` has a plain numpy
twin that computes the same thing with the same floating-point operations, so
the two paths agree to rounding (tested to 1e-12, most results are bitwise
equal). numba is used when it is importable and not switched off:

* environment variable ``NODEGRAPH_MORPH_NO_NUMBA=1`` (read at import) disables it;
* :func:`set_numba_enabled` switches it at run time, :func:`numba_disabled` is a
  context manager for tests and benchmarks.

Kernels are compiled lazily on first use with ``cache=True``, so the compile
cost (a few seconds) is paid once per machine, not once per process. numba
invalidates a cached kernel when the file that defines it changes; after
changing the compile options below, delete the ``__pycache__`` folders (or set
``NUMBA_CACHE_DIR``) so that no kernel compiled with the old options is reused.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

ENV_DISABLE = "NODEGRAPH_MORPH_NO_NUMBA"


def _import_numba() -> Any:
    if os.environ.get(ENV_DISABLE, "").strip() not in ("", "0"):
        return None
    try:
        import numba
    except ImportError:  # pragma: no cover - depends on the environment
        return None
    return numba


_numba = _import_numba()
_enabled: bool = _numba is not None


def numba_available() -> bool:
    """True when numba could be imported (and was not disabled by the environment)."""
    return _numba is not None


def numba_enabled() -> bool:
    """True when the compiled kernels are used for the next call."""
    return _enabled


def set_numba_enabled(enabled: bool) -> bool:
    """Switch the compiled kernels on or off; returns the previous setting.

    Enabling has no effect when numba is not available.
    """
    global _enabled
    previous = _enabled
    _enabled = bool(enabled) and _numba is not None
    return previous


@contextmanager
def numba_disabled() -> Iterator[None]:
    """Context manager that runs its body on the numpy path."""
    previous = set_numba_enabled(False)
    try:
        yield
    finally:
        set_numba_enabled(previous)


def jit(function: F) -> F:
    """Compile ``function`` with ``numba.njit(cache=True)`` when numba is available.

    ``error_model="numpy"`` gives IEEE division (no zero check per division,
    as on the numpy path); kernels guard their divisions themselves.

    Without numba the plain Python function is returned; callers only invoke
    compiled kernels when :func:`numba_enabled` is true, so the slow Python
    version is never used on the hot path.
    """
    if _numba is None:  # pragma: no cover - depends on the environment
        return function
    return _numba.njit(cache=True, nogil=True, error_model="numpy")(function)


def jitable(function: F) -> F:
    """Mark a small helper as callable both from Python and from compiled kernels.

    Under numba this is ``numba.extending.register_jitable``: the helper stays
    an ordinary Python function (the numpy path calls it on arrays) and is
    compiled into the kernels that call it (on scalars). Sharing one definition
    is what keeps the two paths' arithmetic identical. Give such helpers scalar
    arguments only: passing arrays into a compiled helper costs a reference
    count round trip per call, which dominates small kernels.
    """
    if _numba is None:  # pragma: no cover - depends on the environment
        return function
    from numba.extending import register_jitable

    return register_jitable(function)

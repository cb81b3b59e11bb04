"""Parallel baking on one machine: contiguous frame ranges in worker processes.

Each worker process loads the graph once from the job's JSON and evaluates its
range incrementally. Sequence files are written by the workers themselves
(same machine, same file system); the points of single-file outputs come back
to the calling process, which writes the one file. Workers report each frame
through a queue (for the progress callback) and stop between frames when the
bake is aborted (another range failed, or Ctrl-C).

Workers are forked when the calling process runs a single Python thread (fast,
and a script needs no ``if __name__ == "__main__"`` guard). A process with
other threads (a GUI, a Dask client) would risk forking a lock held by one of
them, so workers then come from a ``forkserver`` (a clean process that imported
the engine once), or are spawned where that does not exist; the calling script
then needs the usual ``__main__`` guard of :mod:`multiprocessing`. The
environment variable ``NODEGRAPH_MORPH_START_METHOD`` (``fork``, ``forkserver``,
``spawn``) overrides the choice.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_module
import threading
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from nodegraph_morph.export.errors import BakeError
from nodegraph_morph.export.jobs import BakeCancelled, BakeJob, Chunk, ChunkResult, run_chunk_task

__all__ = ["run_in_processes"]

_PRELOAD = ["nodegraph_morph.export.jobs", "nodegraph_morph.fileformat", "nodes"]

# Set in each worker process by _init_worker.
_progress: Any = None
_abort: Any = None


def _start_method() -> str:
    methods = mp.get_all_start_methods()
    chosen = os.environ.get("NODEGRAPH_MORPH_START_METHOD")
    if chosen:
        if chosen not in methods:
            raise BakeError(
                f"NODEGRAPH_MORPH_START_METHOD={chosen!r} is not available here "
                f"(available: {', '.join(methods)})"
            )
        return chosen
    if "fork" in methods and threading.active_count() == 1:
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def _context() -> mp.context.BaseContext:
    ctx = mp.get_context(_start_method())
    if ctx.get_start_method() == "forkserver":
        ctx.set_forkserver_preload(_PRELOAD)
    return ctx


def _init_worker(progress: Any, abort: Any) -> None:
    global _progress, _abort
    _progress, _abort = progress, abort


def _report(index: int) -> None:
    _progress.put(index)


def _stopped() -> bool:
    return bool(_abort.is_set())


def _process_chunk(job: BakeJob, chunk: Chunk) -> ChunkResult:
    return run_chunk_task(job, chunk, on_frame=_report, should_stop=_stopped)


def _drain(progress: Any, on_frame: Callable[[int], None]) -> None:
    while True:
        try:
            index = progress.get_nowait()
        except queue_module.Empty:
            return
        on_frame(index)


def _as_bake_error(exc: BaseException, chunk: Chunk, frames: tuple[float, ...]) -> BaseException:
    if isinstance(exc, BakeError):
        return exc
    if isinstance(exc, BrokenProcessPool):
        return BakeError(f"a worker process died while baking {chunk.label(frames)} ({exc})")
    return BakeError(f"{chunk.label(frames)}: {type(exc).__name__}: {exc}")


def run_in_processes(job: BakeJob, chunks: list[Chunk], workers: int, *,
                     on_frame: Callable[[int], None],
                     on_result: Callable[[ChunkResult], None]) -> None:
    """Run ``chunks`` of ``job`` in ``workers`` processes.

    ``on_frame(index)`` is called (here, in the calling thread) as each frame is
    evaluated; ``on_result(result)`` with each chunk's result, in chunk order.
    The first failure stops the other workers (after their current frame) and
    is raised as a :class:`BakeError`.
    """
    ctx = _context()
    progress = ctx.Queue()
    abort = ctx.Event()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(progress, abort))
    error: BaseException | None = None
    try:
        futures = {pool.submit(_process_chunk, job, chunk): chunk for chunk in chunks}
        finished: dict[int, ChunkResult] = {}
        next_index = 0
        running = set(futures)
        while running:
            done, running = wait(running, timeout=0.05, return_when=FIRST_COMPLETED)
            _drain(progress, on_frame)
            for future in done:
                exc = future.exception()
                if exc is None:
                    finished[futures[future].index] = future.result()
                elif error is None and not isinstance(exc, BakeCancelled):
                    error = _as_bake_error(exc, futures[future], job.frames)
                    abort.set()
            while error is None and next_index in finished:
                on_result(finished.pop(next_index))
                next_index += 1
        _drain(progress, on_frame)
    except BaseException:
        abort.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        with contextlib.suppress(Exception):
            progress.close()
    if error is not None:
        raise error

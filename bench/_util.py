"""Shared helpers for the benchmark modules.

Every figure is printed beside a plain-numpy baseline measured in the same run,
because absolute timings on shared machines are noisy: the ratio is the figure
that means something.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable


def best_ms(fn: Callable[[], object], repeat: int = 7, warmup: int = 1) -> float:
    """Run ``fn`` ``warmup + repeat`` times; return the fastest run in milliseconds."""
    for _ in range(warmup):
        fn()
    times = []
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            times.append((time.perf_counter() - t0) * 1e3)
    finally:
        if gc_was_enabled:
            gc.enable()
    return min(times)


def report(
    label: str,
    ms: float,
    baseline_ms: float | None = None,
    baseline_label: str = "baseline",
    target: str = "",
) -> None:
    """Print one benchmark line: label, milliseconds, ratio to the baseline, target."""
    line = f"{label:<58s} {ms:10.2f} ms"
    if baseline_ms is not None and baseline_ms > 0:
        ratio = ms / baseline_ms  # (three digits below 0.1, where targets like 0.05 live)
        shown = f"{ratio:6.3f}" if ratio < 0.1 else f"{ratio:6.2f}"
        line += f"   x{shown} of {baseline_label} ({baseline_ms:.2f} ms)"
    if target:
        line += f"   [target {target}]"
    print(line, flush=True)


def section(title: str) -> None:
    """Print a section heading."""
    print(f"\n== {title} ==", flush=True)

"""Run every benchmark module in this package: ``python -m bench [--quick] [names...]``.

Each ``bench/bench_<name>.py`` defines ``run(quick: bool) -> None`` and prints its
figures with :func:`bench._util.report`.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import bench


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("names", nargs="*", help="run only these modules (e.g. engine splines)")
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    args = parser.parse_args(argv)
    modules = sorted(
        m.name[len("bench_"):]
        for m in pkgutil.iter_modules(bench.__path__)
        if m.name.startswith("bench_")
    )
    chosen = args.names or modules
    unknown = sorted(set(chosen) - set(modules))
    if unknown:
        known = ", ".join(modules)
        print(f"unknown benchmark(s): {', '.join(unknown)}; known: {known}", file=sys.stderr)
        return 2
    for name in chosen:
        module = importlib.import_module(f"bench.bench_{name}")
        module.run(quick=args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

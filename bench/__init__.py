"""Benchmarks for nodegraph-morph (run with ``python -m bench``)."""

"""Helpers that edit graph files for the pipeline tests."""

from __future__ import annotations

import json
from pathlib import Path


def add_nodes(graph_file: Path, nodes: list[dict], output: str) -> Path:
    """Append nodes fed by the morph (each record may name its 'input' node) to a graph file."""
    doc = json.loads(graph_file.read_text())
    previous = "morph"
    for record in nodes:
        record = dict(record)
        src = record.pop("input", previous)
        doc["nodes"].append({"position": [0.0, 0.0], "params": {}, **record})
        doc["edges"].append({"from": [src, "mesh"], "to": [record["id"], "mesh"]})
        previous = record["id"]
    doc["settings"]["output"] = output
    graph_file.write_text(json.dumps(doc, indent=1))
    return graph_file

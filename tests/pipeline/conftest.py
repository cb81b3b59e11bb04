"""Pipeline-test fixtures: a copy of the example morph graph, test node types, a Dask cluster."""

from __future__ import annotations

import logging
import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import _pipelinenodes

_pipelinenodes.register_all()


@pytest.fixture(autouse=True, scope="session")
def pipeline_node_types():
    """The ``pipetest.*`` node types, removed again when the session ends."""
    yield
    _pipelinenodes.unregister_all()


@pytest.fixture
def example(tmp_path: Path, graphs_dir: Path, meshes_dir: Path) -> Path:
    """graphs/linear_morph.json (SMPL man -> woman, 6890 vertices, frames 1-24) copied with
    its meshes into a fresh directory, so relative mesh paths resolve against the copy."""
    (tmp_path / "graphs").mkdir()
    (tmp_path / "data" / "meshes").mkdir(parents=True)
    for name in ("smpl_man.obj", "smpl_woman.obj"):
        shutil.copy(meshes_dir / name, tmp_path / "data" / "meshes" / name)
    shutil.copy(graphs_dir / "linear_morph.json", tmp_path / "graphs" / "linear_morph.json")
    return tmp_path / "graphs" / "linear_morph.json"


@pytest.fixture(scope="session")
def dask_cluster():
    """A LocalCluster of two single-threaded worker processes (as on a farm), shared by the
    session's Dask tests."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    yield cluster
    cluster.close()


@pytest.fixture(scope="session")
def dask_client(dask_cluster):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(dask_cluster) as client:
        yield client

"""Mesh files: vertex order kept, clear failures, every supported format."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

import nodegraph_morph as ngm
from nodegraph_morph.errors import MeshFileError, NodeComputeError
from nodegraph_morph.meshio import read_mesh, write_mesh

# Four vertices at only two distinct positions, a quad and a triangle.
DUPLICATES_OBJ = """\
# duplicate positions must not be merged
v 0 0 0
v 1 0 0
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
f 2/1 5/1 3/1 4/1
f -5 -4 -1
"""


def test_obj_keeps_file_order_and_duplicates(tmp_path: Path):
    p = tmp_path / "dup.obj"
    p.write_text(DUPLICATES_OBJ)
    mesh = read_mesh(p)
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0]]
    # the quad is fan-triangulated in place; negative indices count from the end
    assert mesh.faces.tolist() == [[1, 4, 2], [1, 2, 3], [0, 1, 4]]


@pytest.mark.parametrize("ext", [".ply", ".off", ".glb", ".stl"])
def test_other_formats_keep_vertex_order(tmp_path: Path, ext: str):
    rng = np.random.default_rng(3)
    vertices = rng.normal(size=(40, 3))
    vertices[10] = vertices[3]  # a duplicate position
    faces = rng.integers(0, 40, size=(30, 3))
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                  & (faces[:, 0] != faces[:, 2])]
    p = tmp_path / f"m{ext}"
    trimesh.Trimesh(vertices, faces, process=False).export(p)
    mesh = read_mesh(p)
    if ext == ".stl":  # STL stores three corners per triangle, in face order
        np.testing.assert_allclose(mesh.vertices, vertices[faces].reshape(-1, 3), rtol=1e-6)
    else:
        np.testing.assert_allclose(mesh.vertices, vertices, rtol=1e-6)
        assert mesh.faces.tolist() == faces.tolist()


def test_the_shipped_meshes_load_with_their_file_vertex_counts(meshes_dir: Path):
    assert read_mesh(meshes_dir / "ict_neutral.obj").vertex_count == 26719
    assert read_mesh(meshes_dir / "smpl_man.obj").vertex_count == 6890
    man, woman = read_mesh(meshes_dir / "smpl_man.obj"), read_mesh(meshes_dir / "smpl_woman.obj")
    assert man.topology_key == woman.topology_key


def test_failures_are_clear(tmp_path: Path):
    with pytest.raises(MeshFileError, match="no such file"):
        read_mesh(tmp_path / "missing.obj")
    (tmp_path / "empty.obj").write_text("")
    with pytest.raises(MeshFileError, match="empty"):
        read_mesh(tmp_path / "empty.obj")
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(MeshFileError, match="no faces"):
        read_mesh(tmp_path / "points.obj")
    (tmp_path / "lines.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2\n")
    with pytest.raises(MeshFileError, match="fewer than 3 corners"):
        read_mesh(tmp_path / "lines.obj")
    (tmp_path / "bad.obj").write_text("v 0 0 zero\nf 1 1 1\n")
    with pytest.raises(MeshFileError, match="malformed"):
        read_mesh(tmp_path / "bad.obj")
    (tmp_path / "range.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(MeshFileError, match="does not exist"):
        read_mesh(tmp_path / "range.obj")
    (tmp_path / "garbage.ply").write_bytes(b"\x00\x01 not a ply file at all")
    with pytest.raises(MeshFileError, match="cannot read|not a triangle"):
        read_mesh(tmp_path / "garbage.ply")
    cloud = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).normal(size=(10, 3))).export(cloud)
    with pytest.raises(MeshFileError, match="not a triangle mesh|no faces"):
        read_mesh(cloud)
    with pytest.raises(MeshFileError, match="unsupported mesh format"):
        read_mesh(tmp_path / "mesh.fbx")


def test_the_mesh_file_node_names_itself_and_the_file(tmp_path: Path):
    g = ngm.Graph(base_dir=tmp_path)
    g.add_node("mesh.MeshFile", name="head", path="nope.obj")
    with pytest.raises(NodeComputeError, match=r"node 'head': param 'path': .*nope.obj: no such"):
        g.evaluate("head")
    g.set_param("head", "path", "")
    with pytest.raises(NodeComputeError, match="'path' is empty"):
        g.evaluate("head")


@pytest.mark.parametrize("ext", [".obj", ".ply", ".glb", ".npz"])
def test_written_meshes_read_back(tmp_path: Path, meshes_dir: Path, ext: str):
    mesh = read_mesh(meshes_dir / "spot.obj")
    out = tmp_path / f"spot{ext}"
    write_mesh(mesh, out)
    if ext == ".npz":
        data = np.load(out)
        assert np.array_equal(data["vertices"], mesh.vertices)
        assert np.array_equal(data["faces"], mesh.faces)
        return
    back = read_mesh(out)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-6)
    assert np.array_equal(back.faces, mesh.faces)


def test_write_refuses_unknown_formats_and_missing_directories(tmp_path: Path, meshes_dir: Path):
    mesh = read_mesh(meshes_dir / "spot.obj")
    with pytest.raises(MeshFileError, match="cannot write '.fbx'"):
        write_mesh(mesh, tmp_path / "a.fbx")
    with pytest.raises(MeshFileError, match="does not exist"):
        write_mesh(mesh, tmp_path / "no" / "dir" / "a.obj")

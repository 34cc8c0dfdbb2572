"""Meshes: loading, arrays as read-only views, construction from arrays, and refusals of bad input."""

import gc

import numpy as np
import pytest

import mcgim
from conftest import asset

ASSET_FILES = ["woody.obj", "cow.ply", "spot.obj", "spot.glb", "fandisk.obj", "fandisk.gltf", "rocker-arm.off",
               "teapot.obj"]


@pytest.mark.parametrize("name", ASSET_FILES)
def test_loaded_assets_have_vertex_and_face_arrays_of_the_right_shapes(name):
    mesh = mcgim.load_mesh(asset(name))
    v, f = mesh.vertices, mesh.faces
    assert v.dtype == np.float64 and v.ndim == 2 and v.shape[1] == 3 and len(v) > 0
    assert f.dtype == np.uint32 and f.ndim == 2 and f.shape[1] == 3 and len(f) > 0
    assert f.max() < len(v)
    assert np.isfinite(v).all()
    assert mesh.stats()["vertices"] == len(v) and mesh.stats()["faces"] == len(f)
    assert mesh.is_clean and mesh.load_report["input_faces"] >= len(f)


def test_mesh_arrays_are_read_only_views_that_keep_the_mesh_alive():
    mesh = mcgim.load_mesh(asset("woody.obj"))
    first = mesh.vertices
    assert np.shares_memory(first, mesh.vertices)
    assert first.base is mesh
    assert not first.flags.writeable and not mesh.faces.flags.writeable
    with pytest.raises(ValueError):
        first[0, 0] = 1.0
    expected = np.array(first)
    faces = mesh.faces
    del mesh
    gc.collect()
    assert np.array_equal(first, expected) and faces.max() < len(first)


def test_mesh_from_arrays_round_trips():
    loaded = mcgim.load_mesh(asset("spot.obj"))
    raw = mcgim.Mesh(loaded.vertices, loaded.faces, clean=False)
    assert np.array_equal(raw.vertices, loaded.vertices) and np.array_equal(raw.faces, loaded.faces)
    assert not raw.is_clean
    cleaned = mcgim.Mesh(np.array(loaded.vertices), loaded.faces.astype(np.int64))
    assert cleaned.is_clean
    assert np.array_equal(cleaned.vertices, loaded.vertices) and np.array_equal(cleaned.faces, loaded.faces)


def test_mesh_from_lists_is_accepted():
    mesh = mcgim.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], clean=False)
    assert mesh.vertices.shape == (3, 3) and mesh.faces.tolist() == [[0, 1, 2]]


BAD_ARRAYS = [
    (np.zeros((4, 2)), [[0, 1, 2]], "vertices: expected an array of shape (n, 3)"),
    ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "vertices: vertex 0 is not finite"),
    ([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "vertices: vertex 0 is not finite"),
    ("not an array", [[0, 1, 2]], "vertices:"),
    (np.eye(3), [[0, 1, 3]], "faces: face 0 has vertex index 3, outside [0, 3)"),
    (np.eye(3), [[0, -1, 2]], "faces: face 0 has vertex index -1"),
    (np.eye(3), [[0.0, 1.0, 2.0]], "faces: expected integer indices"),
    (np.eye(3), [[0, 1]], "faces: expected an array of shape (m, 3)"),
    (np.eye(3), "faces", "faces:"),
]


@pytest.mark.parametrize("vertices,faces,message", BAD_ARRAYS)
def test_mesh_from_bad_arrays_raises_input_error_with_one_line(vertices, faces, message):
    with pytest.raises(mcgim.InputError) as caught:
        mcgim.Mesh(vertices, faces)
    text = str(caught.value)
    assert text.startswith(message), text
    assert "\n" not in text
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, mcgim.Error)
    assert caught.value.code == "bad_input" and caught.value.exit_code == 2


def test_missing_mesh_file_raises_error_naming_it(tmp_path):
    path = tmp_path / "missing.obj"
    with pytest.raises(mcgim.Error) as caught:
        mcgim.load_mesh(path)
    assert str(caught.value).startswith(str(path) + ":")


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off", ".glb", ".gltf", ".stl"])
def test_garbage_mesh_file_raises_error_naming_it(tmp_path, suffix):
    path = tmp_path / ("garbage" + suffix)
    path.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(mcgim.Error) as caught:
        mcgim.load_mesh(str(path))
    assert str(caught.value).startswith(str(path) + ":")
    assert "\n" not in str(caught.value)

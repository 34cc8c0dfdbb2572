"""Reconstruction as arrays, and the metrics with the keys of `mcgim compare --json`."""

import numpy as np
import pytest

import mcgim

COMPARE_KEYS = {"reference", "approx", "samples", "bbox_diagonal", "rms_ref_to_approx", "rms_approx_to_ref",
                "max_ref_to_approx", "max_approx_to_ref", "normal_rms_ref_to_approx", "normal_rms_approx_to_ref",
                "shading_normal_rms_ref_to_approx", "shading_normal_rms_approx_to_ref", "components",
                "flipped_components", "geometry_psnr_db", "normal_psnr_db", "shading_normal_psnr_db"}


@pytest.mark.parametrize("weld", [False, True])
def test_reconstruction_faces_index_vertices_and_normals_are_unit(spot_image, weld):
    vertices, faces, normals, samples = mcgim.reconstruct(spot_image, weld=weld, return_samples=True)
    assert vertices.shape[1] == 3 and faces.shape[1] == 3 and normals.shape == vertices.shape
    assert faces.dtype == np.uint32 and len(faces) > 1000
    assert faces.max() < len(vertices)
    lengths = np.linalg.norm(normals, axis=1)
    unit = np.abs(lengths - 1) < 1e-5
    assert np.all(unit | (lengths == 0)) and unit.mean() > 0.95
    assert samples.max() < spot_image.width * spot_image.height
    assert spot_image.defined.reshape(-1)[samples].all()
    flat = spot_image.positions.reshape(-1, 3)
    assert np.array_equal(vertices, flat[samples].astype(np.float64))
    if not weld:
        assert len(vertices) == spot_image.defined_samples


def test_compare_of_a_mesh_with_itself_is_zero(spot):
    report = mcgim.compare(spot, spot, samples=10000)
    assert set(report) == COMPARE_KEYS
    assert report["samples"] == 10000
    assert report["rms_ref_to_approx"] <= 1e-9 * report["bbox_diagonal"]
    assert report["max_approx_to_ref"] <= 1e-9 * report["bbox_diagonal"]
    assert report["geometry_psnr_db"] is None or report["geometry_psnr_db"] > 150


def test_compare_of_an_image_with_its_mesh_is_close(spot, spot_image):
    report = mcgim.compare(spot, spot_image, samples=20000)
    assert report["geometry_psnr_db"] > 50
    assert report["rms_ref_to_approx"] > 0


def test_compare_refuses_too_few_samples_and_wrong_types(spot):
    with pytest.raises(mcgim.UsageError):
        mcgim.compare(spot, spot, samples=10)
    with pytest.raises(TypeError):
        mcgim.compare(spot, 42)


def test_watertightness_reports_its_figures(spot, spot_image):
    report = mcgim.watertightness(spot_image, spot)
    assert report["watertight"] and report["reason"] == ""
    assert report["nonmanifold_edges"] == 0 and report["boundary_edges"] == 0
    assert report["mesh"]["genus"] == 0 and report["mesh"]["components"] == 1

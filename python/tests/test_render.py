"""Headless rendering (Vulkan, with the validation layers: any message fails) to RGBA arrays."""

import numpy as np
import pytest

import mcgim

BACKGROUND = np.array([41, 43, 51], dtype=np.uint8)  # the renderer's clear colour (engine/png.h kClearColor)


def test_render_returns_rgba_with_the_model_and_is_deterministic(spot_image):
    first, info = mcgim.render(spot_image, width=160, height=120, validation=True, return_info=True)
    assert first.shape == (120, 160, 4) and first.dtype == np.uint8
    covered = np.any(first[:, :, :3] != BACKGROUND, axis=2)
    assert 0.05 < covered.mean() < 0.95
    assert info["level"] == 0 and info["device"]
    second = mcgim.render([spot_image], width=160, height=120, validation=True)
    assert np.array_equal(first, second)


@pytest.mark.parametrize("mode", ["shaded", "charts", "normals", "wireframe", "seams"])
def test_render_modes_draw_the_model(spot_image, mode):
    pixels = mcgim.render(spot_image, width=64, height=48, mode=mode, view=(120, 10), validation=True)
    assert np.any(pixels[:, :, :3] != BACKGROUND)


def test_render_refuses_bad_options(spot_image):
    with pytest.raises(mcgim.UsageError) as caught:
        mcgim.render(spot_image, mode="cubist")
    assert "cubist" in str(caught.value)
    with pytest.raises(mcgim.UsageError):
        mcgim.render(spot_image, width=0)
    with pytest.raises(mcgim.UsageError):
        mcgim.render(spot_image, level=3)
    with pytest.raises(mcgim.UsageError):
        mcgim.render(spot_image, up="diagonal")
    with pytest.raises(mcgim.UsageError):
        mcgim.render("not a list of images".split())

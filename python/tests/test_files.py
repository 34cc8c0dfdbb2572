"""MCGIM files: write then read is exact (.exr, and .mcz on quantized images); bad files raise naming them."""

import numpy as np
import pytest

import mcgim


def same_image(a, b):
    return (a.width, a.height, a.chart_count) == (b.width, b.height, b.chart_count) and np.array_equal(
        a.positions, b.positions, equal_nan=True) and np.array_equal(a.charts, b.charts)


def test_exr_write_then_read_gives_identical_arrays(spot_image, tmp_path):
    path = tmp_path / "spot.exr"
    mcgim.write(spot_image, path)
    levels = mcgim.read(path)
    assert len(levels) == 1 and same_image(levels[0], spot_image)
    assert levels[0].attributes == spot_image.attributes


def test_mcz_write_then_read_gives_identical_arrays(spot_image, tmp_path):
    mcgim.write(spot_image, tmp_path / "first.mcz", bits=14)
    quantized = mcgim.read(tmp_path / "first.mcz")[0]
    assert quantized.quantization["bits"] == 14
    step = quantized.quantization["step"]
    defined = spot_image.defined
    assert np.abs(quantized.positions[defined] - spot_image.positions[defined]).max() <= step
    mcgim.write(quantized, tmp_path / "again.mcz")
    assert same_image(mcgim.read(tmp_path / "again.mcz")[0], quantized)
    mcgim.write([quantized], tmp_path / "again.exr")
    assert same_image(mcgim.read(tmp_path / "again.exr")[0], quantized)


def test_mcz_bits_are_chosen_against_a_reference(spot, spot_image, tmp_path):
    mcgim.write(spot_image, tmp_path / "chosen.mcz", reference=spot, metric_samples=20000)
    assert 6 <= mcgim.read(tmp_path / "chosen.mcz")[0].quantization["bits"] <= 20


def test_mcz_without_bits_or_reference_raises_usage_error(spot_image, tmp_path):
    with pytest.raises(mcgim.UsageError) as caught:
        mcgim.write(spot_image, tmp_path / "x.mcz")
    assert "no source mesh to choose the bits against" in str(caught.value)
    assert not (tmp_path / "x.mcz").exists()


def test_write_refuses_other_extensions(spot_image, tmp_path):
    with pytest.raises(mcgim.UsageError) as caught:
        mcgim.write(spot_image, tmp_path / "x.png")
    assert str(caught.value) == str(tmp_path / "x.png") + ": the output must be an .exr or .mcz file"


def test_write_into_a_missing_folder_raises_error_naming_the_file(spot_image, tmp_path):
    path = tmp_path / "missing" / "x.exr"
    with pytest.raises(mcgim.Error) as caught:
        mcgim.write(spot_image, path)
    assert str(path) in str(caught.value)


@pytest.mark.parametrize("suffix", [".exr", ".mcz"])
def test_garbage_mcgim_file_raises_input_error_naming_it(tmp_path, suffix):
    path = tmp_path / ("garbage" + suffix)
    path.write_bytes(b"\x89MCZ\r\n\x1a\n" + bytes(range(256)) * 4 if suffix == ".mcz" else bytes(range(256)) * 4)
    with pytest.raises(mcgim.InputError) as caught:
        mcgim.read(path)
    assert str(caught.value).startswith(str(path) + ":")
    assert "\n" not in str(caught.value)


def test_missing_mcgim_file_raises_error_naming_it(tmp_path):
    with pytest.raises(mcgim.Error) as caught:
        mcgim.read(tmp_path / "missing.exr")
    assert str(tmp_path / "missing.exr") in str(caught.value)


def test_image_from_arrays_round_trips(spot_image, tmp_path):
    copy = mcgim.GeometryImage(np.array(spot_image.positions), np.array(spot_image.charts),
                               chart_count=spot_image.chart_count, attributes={"note": "copied"})
    assert same_image(copy, spot_image) and copy.attributes == {"note": "copied"}
    mcgim.write(copy, tmp_path / "copy.exr")
    assert same_image(mcgim.read(tmp_path / "copy.exr")[0], spot_image)


def test_image_from_inconsistent_arrays_raises_input_error(spot_image):
    positions, charts = np.array(spot_image.positions), np.array(spot_image.charts)
    undefined = np.argwhere(~spot_image.defined)[0]
    positions[tuple(undefined)] = (1, 2, 3)
    with pytest.raises(mcgim.InputError) as caught:
        mcgim.GeometryImage(positions, charts)
    assert "has no chart but a position that is not NaN" in str(caught.value)
    with pytest.raises(mcgim.InputError):
        mcgim.GeometryImage(spot_image.positions, charts[:-1])
    with pytest.raises(mcgim.InputError):
        mcgim.GeometryImage(spot_image.positions, charts, chart_count=1)
    with pytest.raises(mcgim.InputError):
        mcgim.GeometryImage(np.zeros((4, 4)), np.zeros((4, 4), dtype=np.uint32))

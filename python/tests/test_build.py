"""Building: a watertight image whose arrays are views, the report, every option, the GIL, progress."""

import inspect
import os
import re
import subprocess
import threading
import time

import numpy as np
import pytest

import mcgim
from conftest import SMALL_BUILD, asset

# The options of `mcgim build --help` (apps/mcgim/cli.cpp addBuildOptions and cmd_build.cpp) that are no keyword of
# build() or write(): the output file, the text/JSON switches, and the normal maps baked beside the output file.
NOT_KEYWORDS = {"help", "output", "json", "quiet", "normal_map"}
CLI_BUILD_OPTIONS = {"budget", "charts", "close_holes", "seed", "seeds", "lambda", "no_smooth_boundaries", "no_grow_charts",
                     "grow_stretch_loss", "no_optimize", "optimize_outer", "optimize_inner", "smoothness",
                     "regularize", "levels", "level_tries", "normal_map", "json", "up", "bits", "max_loss", "seams",
                     "zstd_level", "metric_samples", "quiet", "help", "output"}


def cli_build_options():
    exe = os.environ.get("MCGIM_EXE")
    if not exe:
        return CLI_BUILD_OPTIONS
    text = subprocess.run([exe, "build", "--help"], check=True, capture_output=True, text=True).stdout
    return {name.replace("-", "_") for name in re.findall(r"^\s+(?:-\w,)?--([a-z][a-z-]*)", text, re.M)}


def test_built_image_is_watertight(spot, spot_build):
    levels, report = spot_build
    assert len(levels) == 1
    assert report["watertight"] and report["levels"][0]["watertight"]
    assert mcgim.watertightness(levels[0], spot)["watertight"]


def test_built_image_arrays_are_read_only_views(spot_image):
    image = spot_image
    positions, charts = image.positions, image.charts
    assert positions.shape == (image.height, image.width, 3) and positions.dtype == np.float32
    assert charts.shape == (image.height, image.width) and charts.dtype == np.uint32
    assert positions.base is image and charts.base is image
    assert np.shares_memory(positions, image.positions)
    assert not positions.flags.writeable and not charts.flags.writeable
    defined = image.defined
    assert defined.dtype == np.bool_
    assert np.array_equal(defined, charts != 0xFFFFFFFF)
    assert np.array_equal(defined, ~np.isnan(positions).all(axis=2))
    assert image.defined_samples == int(defined.sum()) > 1000
    assert charts[defined].max() < image.chart_count


def test_build_report_has_the_keys_of_mcgim_build_json(spot_build):
    _, report = spot_build
    assert {"build", "levels", "watertight", "quality"} <= set(report)
    assert report["quality"] is None
    for key in ("seed", "charts", "stretch_efficiency", "width", "height", "packing_efficiency", "reconstruction",
                "optimize_energy", "stage_seconds", "chain_end"):
        assert key in report["build"], key
    assert {"level", "width", "height", "defined_samples", "triangles", "error_rms", "seconds"} <= set(
        report["levels"][0])


def test_build_measures_quality_with_metric_samples(spot):
    levels, report = mcgim.build(spot, budget=1024, levels=1, metric_samples=20000, no_optimize=True)
    assert report["quality"]["samples"] == 20000
    assert report["quality"]["geometry_psnr_db"] > 40


def test_every_cli_build_option_is_a_keyword():
    keywords = set(inspect.signature(mcgim.build).parameters) | set(inspect.signature(mcgim.write).parameters)
    expected = {"lambda_" if name == "lambda" else name for name in cli_build_options() - NOT_KEYWORDS}
    assert expected <= keywords, expected - keywords
    assert set(mcgim.BUILD_OPTIONS) <= set(inspect.signature(mcgim.build).parameters)


def test_unknown_build_keyword_raises_type_error(spot):
    with pytest.raises(TypeError):
        mcgim.build(spot, budgett=4096)


@pytest.mark.parametrize("options,message", [
    ({"budget": 3}, "budget: 3 is not in [16, 1073741824]"),
    ({"charts": 0}, "charts: 0 is not in [1, 100000]"),
    ({"levels": 17}, "levels: 17 is not in [0, 16]"),
    ({"budget": 4096.5}, "budget: expected an integer"),
    ({"smoothness": -1.0}, "smoothness: -1.0 is not in"),
    ({"lambda_": 0}, "lambda_: must be positive"),
    ({"up": "sideways"}, "--up sideways: expected"),
])
def test_build_option_out_of_range_raises_usage_error(spot, options, message):
    with pytest.raises(mcgim.UsageError) as caught:
        mcgim.build(spot, **options)
    assert str(caught.value).startswith(message), str(caught.value)


def test_numpy_integers_are_accepted_as_options(spot):
    levels, _ = mcgim.build(spot, budget=np.int64(1024), levels=np.int32(1), metric_samples=0, no_optimize=True)
    assert levels[0].width * levels[0].height <= 1024


def test_build_records_the_up_axis(spot):
    levels, _ = mcgim.build(spot, budget=1024, levels=1, metric_samples=0, no_optimize=True, up="+z")
    assert levels[0].attributes["up"] == "+z"


def test_build_of_a_mesh_without_faces_raises_input_error():
    with pytest.raises(mcgim.InputError) as caught:
        mcgim.build(mcgim.Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)), **SMALL_BUILD)
    assert "no faces" in str(caught.value)


def test_build_releases_the_gil(spot):
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    ticker = threading.Thread(target=tick)
    ticker.start()
    try:
        start = time.perf_counter()
        mcgim.build(spot, **SMALL_BUILD)
        end = time.perf_counter()
    finally:
        stop.set()
        ticker.join()
    margin = 0.1 * (end - start)
    inside = [t for t in ticks if start + margin < t < end - margin]
    assert end - start > 0.05
    assert len(inside) >= 10, (len(inside), end - start)


def test_progress_reports_stages_and_its_exception_propagates(spot):
    calls = []
    mcgim.build(spot, budget=1024, levels=1, metric_samples=0, no_optimize=True,
                progress=lambda stage, fraction: calls.append((stage, fraction)))
    assert any(stage == "chartify" for stage, _ in calls)
    assert all(0.0 <= fraction <= 1.0 for _, fraction in calls)

    def fail(stage, fraction):
        raise KeyError("stop")

    with pytest.raises(KeyError):
        mcgim.build(spot, budget=1024, levels=1, metric_samples=0, no_optimize=True, progress=fail)


def test_build_takes_a_path(tmp_path):
    levels, report = mcgim.build(asset("woody.obj"), budget=2048, levels=1, metric_samples=0, no_optimize=True)
    assert report["watertight"] and levels[0].chart_count > 0


def test_one_thread_and_two_build_the_same_arrays(spot):
    def built(threads):
        mcgim.set_threads(threads)
        try:
            assert mcgim.active_threads() == threads
            levels, _ = mcgim.build(spot, budget=4096, levels=1, metric_samples=0)
        finally:
            mcgim.set_threads(0)
        return levels[0]

    one, two = built(1), built(2)
    np.testing.assert_array_equal(one.positions, two.positions)
    np.testing.assert_array_equal(one.charts, two.charts)


def test_negative_thread_count_raises_value_error():
    with pytest.raises(ValueError):
        mcgim.set_threads(-1)

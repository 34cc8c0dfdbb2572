"""Fixtures of the mcgim Python tests: the assets folder and one small MCGIM built once per session."""

import os

import pytest

import mcgim

ASSETS = os.environ.get("MCGIM_ASSETS") or os.path.join(os.path.dirname(__file__), "..", "..", "assets")
# The smallest closed asset (spot, genus 0) at a low budget: about a second to build.
SMALL_BUILD = {"budget": 4096, "levels": 1, "metric_samples": 0}


def asset(name):
    return os.path.join(ASSETS, name)


@pytest.fixture(scope="session")
def spot():
    return mcgim.load_mesh(asset("spot.obj"))


@pytest.fixture(scope="session")
def spot_build(spot):
    levels, report = mcgim.build(spot, **SMALL_BUILD)
    return levels, report


@pytest.fixture(scope="session")
def spot_image(spot_build):
    return spot_build[0][0]

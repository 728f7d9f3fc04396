"""Shared fixtures: the default design built once per test session."""

from pathlib import Path

import pytest

from pipeline.design.build import compute
from pipeline.sim3d import mjcf

BOM = Path(__file__).resolve().parents[1] / "bom"


@pytest.fixture(scope="session")
def built():
    """``pipeline.design.build.compute`` of the repository's bom/ (parts from the cache)."""
    return compute(BOM, progress=False)


@pytest.fixture(scope="session")
def spec(built):
    """The MuJoCo ``WalkerSpec`` of the default design."""
    return mjcf.design_spec(built)

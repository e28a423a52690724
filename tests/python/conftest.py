"""Shared pytest options: every Python test runs against one built FMU."""
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def pytest_addoption(parser):
    parser.addoption(
        "--fmu",
        default=str(ROOT / "dist" / "RoadAdhesionEstimator.fmu"),
        help="path of the FMU under test (built by `make fmu`)",
    )


@pytest.fixture(scope="session")
def fmu_path(request) -> str:
    path = os.path.abspath(request.config.getoption("--fmu"))
    if not os.path.isfile(path):
        pytest.fail(f"FMU not found at {path}; run `make fmu` first")
    return path

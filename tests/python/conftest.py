"""Shared pytest options and fixtures: every Python test runs against one built FMU, and each
paper case runs at most once per session however many tests read it."""
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from roadsim import paper
from roadsim.driver import Results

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


@pytest.fixture(scope="session")
def paper_run(fmu_path) -> Callable[[paper.Case], Results]:
    """`paper.run_case` on the session's FMU, memoised per case (the runs are deterministic)."""
    runs: dict[paper.Case, Results] = {}

    def run(case: paper.Case) -> Results:
        if case not in runs:
            runs[case] = paper.run_case(fmu_path, case)
        return runs[case]

    return run


@pytest.fixture(scope="session")
def unchecked_tables(tmp_path_factory) -> dict[str, str]:
    """The campaign's tables (`roadsim.robustness.TABLES`) without their vehicle record, by plant
    name: unchecked against the parameters, so only the runtime table monitor can find another
    car's table (docs/method.md#table-vehicle-record)."""
    import json

    from roadsim.robustness import TABLES

    out = {}
    for name, path in TABLES.items():
        t = json.loads(Path(path).read_text())
        t.pop("vehicle", None)
        t["version"] = 2
        copy = tmp_path_factory.mktemp("unchecked") / Path(path).name
        copy.write_text(json.dumps(t))
        out[name] = str(copy)
    return out

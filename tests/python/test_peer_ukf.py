"""Correctness cross-check of the peer comparison: our plain UKF (Rust, the estimator's own
MuFilter with filterType 0 settings) and a filterpy UKF with the same model, sigma points, Q,
R and inputs give the same μ trajectory (examples/peer_ukf_filterpy.py does the work and
documents what makes it apples to apples). No timing is asserted here.

Needs cargo (it builds and runs `examples/ukf_trajectory.rs` in release) but no FMU.
"""
import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _peer():
    spec = importlib.util.spec_from_file_location("peer_ukf_filterpy", ROOT / "examples" / "peer_ukf_filterpy.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    if shutil.which("cargo") is None:
        pytest.fail("cargo is needed to build examples/ukf_trajectory.rs")
    peer = _peer()
    # 3 s of the paper's S1: 1 s straight (no excitation, μ wanders under noise and meets the
    # clamp) and 2 s at 2.22° (μ moves under excitation), so clamping, projection and the
    # measurement-driven update all take part.
    rows = peer.plant_inputs(3.0)
    return peer, peer.compare(rows, repeats=1, workdir=str(tmp_path_factory.mktemp("peer")))


def test_filterpy_and_rust_ukf_give_the_same_mu_trajectory(comparison):
    peer, res = comparison
    # The bound; the two differ only by rounding (see MU_TOLERANCE in the script).
    assert res["mu_max_abs_diff"] <= peer.MU_TOLERANCE, res


def test_measurement_model_is_the_same_on_both_sides(comparison):
    _, res = comparison
    # Same formulas, same IEEE double operations in the same order and the same libm
    # (Python's math calls the C library, as Rust's f64 methods do): agreement to rounding.
    # 1e-12 relative leaves room for a libm that rounds tan/atan differently by an ulp.
    assert res["h_max_rel_diff"] <= 1e-12, res
    assert res["y_max_abs_diff"] <= 1e-12, res


def test_the_cross_check_is_not_vacuous(comparison):
    _, res = comparison
    # A trajectory that never moved would match trivially: μ must have travelled over a
    # range of at least 0.1 (it starts at muInitial = 0.5) and differ between wheels.
    lo, hi = res["mu_range_rust"]
    assert hi - lo >= 0.1, res
    assert np.ptp(res["mu_final_rust"]) > 0.0, res

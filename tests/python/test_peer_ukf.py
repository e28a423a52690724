"""Correctness cross-check of the peer comparison: our plain UKF (Rust, the estimator's own
MuFilter with filterType 0 settings and its own measurement model) and a filterpy UKF with an
independently written numpy model, the same sigma points, Q and inputs give the same H, R and
μ trajectory (examples/peer_ukf_filterpy.py does the work and documents what makes it apples
to apples). No timing is asserted here.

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
    workdir = str(tmp_path_factory.mktemp("peer"))
    return peer, peer.compare(rows, repeats=1, workdir=workdir), rows, workdir


def test_filterpy_and_rust_ukf_give_the_same_mu_trajectory(comparison):
    peer, res, _, _ = comparison
    # MU_TOLERANCE (1e-6): the two differ only by rounding (its comment in the script says why).
    assert res["mu_max_abs_diff"] <= peer.MU_TOLERANCE, res


def test_measurement_model_is_the_same_on_both_sides(comparison):
    _, res, _, _ = comparison
    # Same formulas and the same libm (numpy's and Python's tan/atan/sqrt call the C library,
    # as Rust's f64 methods do); numpy's matrix products in R and the covariance average may
    # round in another order, so agreement to a few ulps of the largest entry (~2e-16
    # measured). 1e-12 relative leaves room for a libm that rounds tan/atan differently by
    # an ulp; the smallest model change tried (R without its curvature part) moves R by 1e-3.
    assert res["h_max_rel_diff"] <= 1e-12, res
    assert res["y_max_abs_diff"] <= 1e-12, res
    assert res["r_max_rel_diff"] <= 1e-12, res


def test_the_cross_check_is_not_vacuous(comparison):
    _, res, _, _ = comparison
    # A trajectory that never moved would match trivially: μ must have travelled over a
    # range of at least 0.1 (it starts at muInitial = 0.5) and differ between wheels.
    lo, hi = res["mu_range_rust"]
    assert hi - lo >= 0.1, res
    assert np.ptp(res["mu_final_rust"]) > 0.0, res
    # The slip-error terms must take part: at some sample they make up at least a tenth of
    # the a_x and a_y variances in R (measured 0.77 and 0.18 on these 3 s).
    assert min(res["r_slip_share_max"][:2]) >= 0.1, res


def test_a_model_difference_fails_the_cross_check(comparison):
    # The peer's R without the curvature part (the smallest term of the model, per wheel
    # (F+ + F− − 2F0)/√18·μ): the μ's must part by more than 100× the tolerance (9e-4
    # measured), so the tolerance cannot hide a missing piece of the model.
    peer, _, rows, workdir = comparison

    def without_curvature(r_nominal, sample, mu):
        h, s, k, c, y = sample
        return peer.measurement_noise(r_nominal, (h, s, None if k is None else 0.0 * k, c, y), mu)

    res = peer.compare(rows, repeats=1, workdir=workdir, noise=without_curvature)
    assert res["mu_max_abs_diff"] > 100 * peer.MU_TOLERANCE, res

"""The paper's experiments as regression tests, through the FMU under fmpy.

Reproducing mode: the plant's `force` (CarSim-like) tire scaling, with the estimator set up
as `roadsim.paper.setup("force")` (see docs/experiments.md for why this is the mode in which
the paper's small-angle AUKF accuracy is physically possible). Thresholds are the paper's
Table 3 values; metrics use the last 2 s of each steering level (roadsim.metrics).
"""
import numpy as np
import pytest

from roadsim import paper
from roadsim.metrics import scenario_metrics, valid_violations


def run(paper_run, case, signal="mu"):
    res = paper_run(case)
    return res, scenario_metrics(res, paper.segments(case.scenario), signal=signal)


# Table 3 (simulation, S1): relative error, small angle / large angle.
TABLE3 = {0.85: (0.029, 0.059), 0.32: (0.053, 0.0625)}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_large_angle_matches_paper_table3(paper_run, mu):
    _, m = run(paper_run, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["large"].rel_err <= TABLE3[mu][1], m["large"]


@pytest.mark.xfail(strict=True, reason=(
    "known gap (docs/experiments.md, attribution): the tire-curve form. The plant's Magic-Formula "
    "curve lies 4 % below Dugoff's linear branch at μ 0.85 and above its tail at 0.32; measured "
    "4.1 % / 5.8 % vs the paper's 2.9 % / 5.3 %. The same runs on a Dugoff-curve plant read "
    "0.7 % / 0.2 % (tests/python/test_tire_attribution.py). With tireModel 1 and the plant's own .tir "
    "the values hold (test_s1_small_angle_matches_paper_table3_with_the_matching_tir)"))
@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_small_angle_matches_paper_table3(paper_run, mu):
    _, m = run(paper_run, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["small"].rel_err <= TABLE3[mu][0], m["small"]


# Regression guard for the small angle until the gap above is closed: the measured 4.1 % / 5.8 %
# plus about 1.5 points for seed and platform variation.
SMALL_GUARD = {0.85: 0.06, 0.32: 0.073}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_small_angle_regression_guard(paper_run, mu):
    _, m = run(paper_run, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["small"].rel_err <= SMALL_GUARD[mu], m["small"]
    if mu == 0.85:  # supported through the level; on 0.32 the AUKF's σ (tire-model bound at
        # utilisation 0.8: 9.7 % of μ) cannot put 2σ inside ±10 %, so it is not flagged valid
        assert m["small"].valid_share > 0.9


# Table 4 (HIL, S2): relative error, 2.78° / 3.89°. The paper's 9.4 % at μ 0.32 contradicts its own
# 0.017 absolute error (5.3 % of 0.32); the stricter, consistent 5.3 % is used.
TABLE4 = {0.85: (0.023, 0.059), 0.32: (0.053, 0.0625)}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s2_hil_matches_paper_table4(paper_run, mu):
    _, m = run(paper_run, paper.Case("S2", mu, "hil", 1, "force"))
    assert m["small"].rel_err <= TABLE4[mu][0], m["small"]
    assert m["large"].rel_err <= TABLE4[mu][1], m["large"]


@pytest.mark.parametrize("preset", paper.PRESETS)
@pytest.mark.parametrize("mu", paper.MUS)
def test_s2_segmented_estimate_beats_plain_ukf(paper_run, preset, mu):
    _, ours = run(paper_run, paper.Case("S2", mu, preset, 1, "force"))
    # The paper's "UKF algorithm" is the plain filter alone over the whole range: the filter
    # output (muAukf) of a filterType = 0 run.
    _, ukf = run(paper_run, paper.Case("S2", mu, preset, 0, "force"), signal="muAukf")
    # Figs. 9 / 14: at each steering level the AUKF + rack estimate is closer to the truth.
    for level in ("small", "large"):
        assert ours[level].abs_err < ukf[level].abs_err, (level, ours[level], ukf[level])


@pytest.mark.parametrize("mu", paper.MUS)
def test_rack_force_observer_tracks_the_plant(paper_run, mu):
    res, _ = run(paper_run, paper.Case("S1", mu, "sim", 1, "force"))
    t = res.time
    for t0, t1 in ((5.0, 7.0), (11.0, 13.0)):
        w = (t >= t0) & (t < t1)
        true, est = res.truth["rackForce"][w].mean(), res.outputs["rackForce"][w].mean()
        # Steady state: the ESO's model is the plant's rigid limit, so its mean error must be far
        # below the 40 N rack-force resolution (the table inversion's own granularity).
        assert abs(est - true) < 20.0, (t0, est, true)


@pytest.mark.parametrize("preset", paper.PRESETS)
@pytest.mark.parametrize("scenario", ["S1", "S2"])
@pytest.mark.parametrize("mu", paper.MUS)
def test_peak_mode_valid_estimates_are_within_ten_percent(paper_run, scenario, mu, preset):
    # Physical tires: μ is invisible in the linear range. Wherever the FMU claims `valid`, the
    # fused μ must be within 10 % of the truth; elsewhere it must say it does not know.
    res = paper_run(paper.Case(scenario, mu, preset, 1, "peak"))
    v = valid_violations(res, 0.10)
    assert v["violations"] == 0, v
    assert np.all(np.isfinite(res.outputs["mu"]))


# Force plant: valid means σ ≤ 5 % of μ̂ (maxValidRelStd), i.e. 2σ inside ±10 %. Measured per source
# (force plant, both presets, 8 levels) |error|/σ has a 95th percentile of at most 2.1, except the
# AUKF in hil (2.7–4.4), so at most 5 % of the valid samples may leave ±10 %.
VALID_BAD_SHARE = 0.05


@pytest.mark.parametrize("scenario,preset,mu", [
    (sc, pr, mu) for sc in ("S1", "S2") for pr in paper.PRESETS for mu in paper.MUS])
def test_force_mode_valid_estimates_are_within_ten_percent(paper_run, scenario, preset, mu):
    res, _ = run(paper_run, paper.Case(scenario, mu, preset, 1, "force"))
    v = valid_violations(res, 0.10)
    share = v["violations"] / max(v["valid_samples"], 1)
    assert share <= VALID_BAD_SHARE, v


@pytest.mark.parametrize("preset", paper.PRESETS)
def test_force_mode_valid_where_sigma_supports_it(paper_run, preset):
    # A flag that is never true is useless too. On μ = 0.85 in S1 both sources' σ sit below 5 % of
    # μ (AUKF 4.0 % at 2.22°, rack 2.7 % at 11.11°) and their errors below 6 %. Small level: 0.2 s
    # recovery and ≤ 0.4 s convergence leave ≥ 93 % of its 6 s, so ≥ 90 %. Large level: the step
    # to 11.11° leaves the car turning in for ≈ 1.05 s (|a_y − v_x r| up to 1 m/s²), while the rack
    # force is not the quasi-static one the table stores (docs/method.md#mu-change): ≥ 80 %.
    _, m = run(paper_run, paper.Case("S1", 0.85, preset, 1, "force"))
    for level, least in (("small", 0.9), ("large", 0.8)):
        assert m[level].valid_share >= least, m[level]


# --- Tire option: the plant on resources/paper_car.tir, the estimator on the same file ---------
# (tireModel 1). The model mismatch that keeps the Dugoff estimator above Table 3's small-angle
# values is gone, so the paper's values hold as they stand.


@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_small_angle_matches_paper_table3_with_the_matching_tir(paper_run, mu):
    _, m = run(paper_run, paper.Case("S1", mu, "sim", 1, "force", tire="tir"))
    assert m["small"].rel_err <= TABLE3[mu][0], m["small"]
    assert m["large"].rel_err <= TABLE3[mu][1], m["large"]


# S2 HIL with the matching .tir is no worse than the default set-up (Dugoff estimator, plant's own
# curve) measured before the option existed: 1.5 % / 0.3 % at μ 0.85, 3.2 % / 1.2 % at 0.32
# (results/table.md), plus 0.5 points for seed and platform variation; and within Table 4.
TABLE4_TODAY = {0.85: (0.015, 0.003), 0.32: (0.032, 0.012)}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s2_hil_with_the_matching_tir_no_worse_than_before(paper_run, mu):
    _, m = run(paper_run, paper.Case("S2", mu, "hil", 1, "force", tire="tir"))
    for i, level in enumerate(("small", "large")):
        assert m[level].rel_err <= TABLE4_TODAY[mu][i] + 0.005, m[level]
        assert m[level].rel_err <= TABLE4[mu][i], m[level]


@pytest.mark.parametrize("tire", ["tir", "tir_ky+10", "dugoff"])
def test_tire_option_never_valid_when_more_than_ten_percent_off(paper_run, tire):
    # The option may change how often the estimate is valid, never whether a valid one is
    # right: not one valid sample outside ±10 % (S1 hil μ 0.32: the case with the largest
    # AUKF error of the tire-option runs).
    res, _ = run(paper_run, paper.Case("S1", 0.32, "hil", 1, "force", tire=tire))
    v = valid_violations(res, 0.10)
    assert v["violations"] == 0, v

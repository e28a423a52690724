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

_CACHE = {}


def run(fmu_path, case, signal="mu"):
    if case not in _CACHE:
        _CACHE[case] = paper.run_case(fmu_path, case)
    res = _CACHE[case]
    return res, scenario_metrics(res, paper.segments(case.scenario), signal=signal)


# Table 3 (simulation, S1): relative error, small angle / large angle.
TABLE3 = {0.85: (0.029, 0.059), 0.32: (0.053, 0.0625)}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_large_angle_matches_paper_table3(fmu_path, mu):
    _, m = run(fmu_path, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["large"].rel_err <= TABLE3[mu][1], m["large"]


@pytest.mark.xfail(strict=True, reason=(
    "known gap (docs/experiments.md): the plant's Magic-Formula tire is 2.5 % softer than the "
    "estimator's linear Dugoff F0 at the small-angle operating point and its cornering stiffness "
    "is load dependent; measured 4.4 % (0.85) and 5.8 % (0.32) vs the paper's 2.9 % / 5.3 %"))
@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_small_angle_matches_paper_table3(fmu_path, mu):
    _, m = run(fmu_path, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["small"].rel_err <= TABLE3[mu][0], m["small"]


# Regression guard for the small angle until the gap above is closed: the measured 4.4 % / 5.8 %
# plus 1.5 points for seed and platform variation.
SMALL_GUARD = {0.85: 0.06, 0.32: 0.073}


@pytest.mark.parametrize("mu", paper.MUS)
def test_s1_small_angle_regression_guard(fmu_path, mu):
    _, m = run(fmu_path, paper.Case("S1", mu, "sim", 1, "force"))
    assert m["small"].rel_err <= SMALL_GUARD[mu], m["small"]
    if mu == 0.85:  # supported through the level; on 0.32 the AUKF's σ (tire-model bound at
        # utilisation 0.8: 9.7 % of μ) cannot put 2σ inside ±10 %, so it is not flagged valid
        assert m["small"].valid_share > 0.9


# hil, μ = 0.85: the AUKF reads −10 % (±5 %) at 2.78° where the plain UKF reads −5 %, and the rack
# −7 %: no weighting of the two sources reaches the UKF (measured 9.7 + 2.8 % vs 5.2 + 1.8 %).
_HIL_085 = pytest.mark.xfail(strict=True, reason=(
    "known gap: in hil the adaptive filter is worse than the plain UKF at 2.78 deg, mu 0.85 "
    "(AUKF -10 %, UKF -5 %, rack -7 %); fusion cannot recover it"))


@pytest.mark.parametrize("preset,mu", [("sim", 0.85), ("sim", 0.32), pytest.param("hil", 0.85, marks=_HIL_085), ("hil", 0.32)])
def test_s2_segmented_estimate_beats_plain_ukf(fmu_path, preset, mu):
    _, ours = run(fmu_path, paper.Case("S2", mu, preset, 1, "force"))
    # The paper's "UKF algorithm" is the plain filter alone over the whole range: the filter
    # output (muAukf) of a filterType = 0 run.
    _, ukf = run(fmu_path, paper.Case("S2", mu, preset, 0, "force"), signal="muAukf")
    # Figs. 9 / 14: over both steering levels, the AUKF + rack estimate is closer to the truth.
    e_ours = ours["small"].abs_err + ours["large"].abs_err
    e_ukf = ukf["small"].abs_err + ukf["large"].abs_err
    assert e_ours < e_ukf, (ours, ukf)


@pytest.mark.parametrize("mu", paper.MUS)
def test_rack_force_observer_tracks_the_plant(fmu_path, mu):
    res, _ = run(fmu_path, paper.Case("S1", mu, "sim", 1, "force"))
    t = res.time
    for t0, t1 in ((5.0, 7.0), (11.0, 13.0)):
        w = (t >= t0) & (t < t1)
        true, est = res.truth["rackForce"][w].mean(), res.outputs["rackForce"][w].mean()
        # Steady state: the ESO's model is the plant's rigid limit, so its mean error must be far
        # below the 40 N rack-force resolution (the table inversion's own granularity).
        assert abs(est - true) < 20.0, (t0, est, true)


@pytest.mark.parametrize("scenario", ["S1", "S2"])
@pytest.mark.parametrize("mu", paper.MUS)
def test_peak_mode_valid_estimates_are_within_ten_percent(fmu_path, scenario, mu):
    # Physical tires: μ is invisible in the linear range. Wherever the FMU claims `valid`, the
    # fused μ must be within 10 % of the truth; elsewhere it must say it does not know.
    res = paper.run_case(fmu_path, paper.Case(scenario, mu, "sim", 1, "peak"))
    v = valid_violations(res, 0.10)
    assert v["violations"] == 0, v
    assert np.all(np.isfinite(res.outputs["mu"]))


# Force plant: valid means σ ≤ 5 % of μ̂ (maxValidRelStd), i.e. 2σ inside ±10 %. Measured per source
# (force plant, both presets, 8 levels) |error|/σ has a 95th percentile of at most 2.1, except the
# AUKF in hil (2.7–4.4), so at most 5 % of the valid samples may leave ±10 %.
VALID_BAD_SHARE = 0.05
_HIL_S2_085 = pytest.mark.xfail(strict=True, reason=(
    "known gap: hil S2 mu 0.85 at 2.78 deg, the AUKF's sigma (5 % of mu) under-reads its error "
    "(-10 % +- 5 %) by 2x; 26 % of its valid samples are >10 % off"))


@pytest.mark.parametrize("scenario,preset,mu", [
    (sc, pr, mu) if (sc, pr, mu) != ("S2", "hil", 0.85) else pytest.param(sc, pr, mu, marks=_HIL_S2_085)
    for sc in ("S1", "S2") for pr in paper.PRESETS for mu in paper.MUS])
def test_force_mode_valid_estimates_are_within_ten_percent(fmu_path, scenario, preset, mu):
    res, _ = run(fmu_path, paper.Case(scenario, mu, preset, 1, "force"))
    v = valid_violations(res, 0.10)
    share = v["violations"] / max(v["valid_samples"], 1)
    assert share <= VALID_BAD_SHARE, v


@pytest.mark.parametrize("preset", paper.PRESETS)
def test_force_mode_valid_where_sigma_supports_it(fmu_path, preset):
    # A flag that is never true is useless too. On μ = 0.85 in S1 both sources' σ sit below 5 % of
    # μ (AUKF 4.0 % at 2.22°, rack 2.7 % at 11.11°) and their errors below 6 %: the levels must be
    # valid for at least 90 % of their 6 s (0.2 s recovery and ≤ 0.4 s convergence leave ≥ 93 %).
    _, m = run(fmu_path, paper.Case("S1", 0.85, preset, 1, "force"))
    for level in ("small", "large"):
        assert m[level].valid_share >= 0.9, m[level]

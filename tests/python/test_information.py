"""The information reference (roadsim.information, docs/method.md#information-reference): the
plants' μ sensitivities and the Fisher information per path, each against a stated threshold."""
import copy
import math

import numpy as np
import pytest

from roadsim import information as inf
from roadsim import vehicle
from roadsim.driver import run_scenario
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.plants.brush import BrushPlant, brush_lateral
from roadsim.scenario import DEG, KMH, Scenario, constant
from roadsim.sensors import PRESETS

STEP = 1e-3
HIL = tuple(PRESETS["hil"].noise[k] for k in ("longitudinalAcceleration", "lateralAcceleration", "yawRate"))


def drive(plant, delta_deg, mu, kmh=80.0, duration=2.0):
    """The plant after `duration` of a steady steering angle (no FMU, exact sensors)."""
    sc = Scenario("info", duration, kmh * KMH, constant(delta_deg * DEG), constant(mu), "none")
    plant.reset(sc, STEP)
    for _ in range(int(round(duration / STEP))):
        plant.sensors()
        plant.step(STEP)
    return plant


def full_evaluation(plant, mu: float) -> dict:
    """(a_x, a_y, ṙ, F_e) of a copy of the plant whose road μ is `mu`, through its own refresh."""
    p = copy.deepcopy(plant)
    if isinstance(p, VehiclePlant):
        p.mu = (mu,) * 4
        p._mu_arr[:] = mu
        vehicle.evaluate(p.packed, p.x, p.fz, p._mu_arr, p.t_wheel, p.t_motor, p.xdot, p.aux)
        p._refresh()
    else:
        p.mu = [mu] * 4
        p._xdot = p._derivative(p.x)
    t = p.truth()
    return np.array([t["ax"], t["ay"], t["yawAcc"], t["rackForce"]])


PLANTS = {"peak": lambda: VehiclePlant(PlantParams.from_estimator(), mode="peak"),
          "force": lambda: VehiclePlant(PlantParams.from_estimator(), mode="force"),
          "brush": BrushPlant}


@pytest.mark.parametrize("name", PLANTS)
@pytest.mark.parametrize("delta", [1.0, 4.0])
def test_sensitivity_matches_two_full_evaluations(name, delta):
    # A brute-force central difference of two whole evaluations (a copy of the plant at μ ± h,
    # h = 1e-3, ten times MU_EPS) against mu_sensitivity: truncation error O(h²) ≈ 1e-6 of
    # the value, so 1e-4 relative (plus a floor far below any signal's noise) is a wrong
    # channel, sign or held quantity, not the step.
    plant = drive(PLANTS[name](), delta, 0.5)
    s = plant.mu_sensitivity()
    s = np.array([s[k] for k in inf.SENSITIVITIES])
    h = 1e-3
    brute = (full_evaluation(plant, 0.5 + h) - full_evaluation(plant, 0.5 - h)) / (2 * h)
    floor = np.array([1e-5, 1e-5, 1e-5, 1e-3])  # m/s², m/s², rad/s², N per unit μ
    assert np.all(np.abs(s - brute) <= 1e-4 * np.abs(brute) + floor), (s, brute)
    assert abs(s[1]) > 1e-3  # the test sees a live lateral channel


def test_peak_tire_hides_mu_at_small_slip_force_mode_scales():
    # At 0.15° and 80 km/h (a_y ≈ 0.45 m/s², tires linear) a physical (`peak`) tire's force does
    # not depend on μ: |∂a_y/∂μ| below 1 % of a_y/μ. With the whole curve scaled (`force`)
    # ∂a_y/∂μ = a_y/μ, to rounding (1e-6).
    mu = 0.8
    peak = drive(PLANTS["peak"](), 0.15, mu)
    force = drive(PLANTS["force"](), 0.15, mu)
    ay_p, ay_f = peak.truth()["ay"], force.truth()["ay"]
    assert ay_p > 0.3 and ay_f > 0.3
    assert abs(peak.mu_sensitivity()["dAyDmu"]) < 0.01 * ay_p / mu
    assert force.mu_sensitivity()["dAyDmu"] == pytest.approx(ay_f / mu, rel=1e-6)


@pytest.mark.parametrize("lam", [0.02, 0.1, 0.5, 0.9])
def test_brush_tire_sensitivity_is_quadratic_in_slip_not_zero(lam):
    # The parabolic-pressure brush model slides at the trailing edge from the first slip, so
    # it has no partial-sliding onset below which μ is invisible: with λ = C_α|tan α|/(3D),
    # F_y = D(1 − (1 − λ)³) gives ∂F_y/∂D relative to F_y/D = λ(3 − 2λ)/(3 − 3λ + λ²) ≈ λ, and
    # M_z = −D a λ(1 − λ)³ gives 3λ/(1 − λ): the aligning moment (the rack) feels μ three times
    # sooner. Both against a central difference in D to 1e-6; at full sliding F_y = D.
    c_a, a_c, d = 60_000.0, 0.075, 3000.0
    tan_a = 3.0 * d * lam / c_a
    h = 1e-4 * d
    (fy_p, mz_p), (fy_m, mz_m) = brush_lateral(c_a, d + h, a_c, tan_a), brush_lateral(c_a, d - h, a_c, tan_a)
    fy, mz = brush_lateral(c_a, d, a_c, tan_a)
    rel_fy = (fy_p - fy_m) / (2 * h) / (fy / d)
    rel_mz = (mz_p - mz_m) / (2 * h) / (mz / d)
    assert rel_fy == pytest.approx(lam * (3 - 2 * lam) / (3 - 3 * lam + lam * lam), rel=1e-6)
    assert rel_mz == pytest.approx(3 * lam / (1 - lam), rel=1e-6)
    assert rel_fy > 0.9 * lam
    fy_s, _ = brush_lateral(c_a, d, a_c, 2 * 3.0 * d / c_a)
    assert fy_s == d


@pytest.fixture(scope="module")
def force_step(fmu_path):
    """`force` plant, 50 km/h, μ 0.5, hil: 1 s straight, then a steady 6° (rack segment) to 5 s."""
    plant = VehiclePlant(PlantParams.from_estimator(), mode="force")
    sc = Scenario("info_step", 5.0, 50 * KMH, lambda t: 0.0 if t < 1.0 else 6.0 * DEG, constant(0.5), "hil", 11)
    return run_scenario(fmu_path, plant, sc, STEP, {}, sensitivities=True)


def limit(res):
    return (2.0 / (inf.OBSERVABLE * res.truth["mu"])) ** 2


def test_straight_driving_is_not_observable(fmu_path, force_step):
    # Straight ahead at 80 km/h on the physical (`peak`) plant the tires carry no lateral force
    # and the drive slip is tiny: J of either path stays below 1e-3 of the 5 % limit (nothing
    # observable, not almost). The `force` plant's drive force scales with μ at a given slip,
    # so its a_x channel carries a little (drag and rolling resistance, ≈ 0.15 m/s²): still
    # below a tenth of the limit.
    plant = VehiclePlant(PlantParams.from_estimator(), mode="peak")
    sc = Scenario("info_straight", 2.0, 80 * KMH, constant(0.0), constant(0.5), "hil", 11)
    res = run_scenario(fmu_path, plant, sc, STEP, {}, sensitivities=True)
    for run, bound in ((res, 1e-3), (force_step, 0.1)):
        ref = inf.reference(run, HIL, {}, STEP)
        straight = run.time < 1.0
        for path in inf.PATHS:
            assert (ref[f"J_{path}"][straight] / limit(run)[straight]).max() < bound, (path, bound)


def test_large_steady_step_is_rack_observable(force_step):
    # A steady 6° at μ 0.5 on the `force` plant: from 1.5 s after the step every sample is
    # rack-observable, with 2/√J at most half the 5 % limit (a margin, not a coincidence).
    ref = inf.reference(force_step, HIL, {}, STEP)
    steady = force_step.time >= 2.5
    assert ref["observable_rack"][steady].all()
    two_sigma = 2.0 / np.sqrt(ref["J_rack"][steady])
    assert (two_sigma / force_step.truth["mu"][steady]).max() < 0.5 * inf.OBSERVABLE


def test_held_host_step_reduces_information_by_the_sample_count(force_step):
    # The same drive received at 5 ms holds a fifth of the samples: over the same windows the
    # AUKF path's J falls by 5 (the window T_a is the same, R does not change with h); the
    # rack's with the sensor-noise design (esoHeldInput false: no held torque learned) by the
    # mean's 2T/h − 1 = 199 over 39 samples, times the design's own small change of variance.
    # Both within 5 % over the steady turn.
    steady = force_step.time >= 2.5
    fine = inf.reference(force_step, HIL, {"esoHeldInput": False}, STEP)
    held = inf.reference(force_step, HIL, {"esoHeldInput": False}, 5 * STEP)
    aukf = np.median(fine["J_aukf"][steady] / held["J_aukf"][steady])
    assert aukf == pytest.approx(5.0, rel=0.05)
    noise = inf.eso_force_noise({}, (STEP, 5 * STEP))
    var = {d["host_step"]: d["long_run_variance"][0] for d in noise["designs"] if d["torque"] == "sample"}
    expect = 199 / 39 * var[5 * STEP] / var[STEP]
    rack = np.median(fine["J_rack"][steady] / held["J_rack"][steady])
    assert rack == pytest.approx(expect, rel=0.05)
    assert math.isclose(expect, 5.0, rel_tol=0.05)


def test_coverage_counts_the_blend_for_both_paths():
    # Eight samples: observable by the AUKF in the first four, by the rack in the last four;
    # published aukf, blend, rack, blend / rack, rack, aukf, blend; all valid but the third
    # and the seventh. The blend is valid for both paths (both sources must be then), a valid
    # rack sample is not the AUKF's; counts exact.
    obs_a = np.array([1, 1, 1, 1, 0, 0, 0, 0], bool)
    ref = {"observable_aukf": obs_a, "observable_rack": ~obs_a}
    segment = np.array([0, 1, 2, 1, 2, 2, 0, 1])
    valid = np.array([1, 1, 0, 1, 1, 1, 0, 1], bool)
    c = inf.coverage(ref, valid, segment)
    assert c["aukf"] == dict(observable=4, published=3, covered=3, valid=4, valid_unobservable=1)
    assert c["rack"] == dict(observable=4, published=3, covered=3, valid=5, valid_unobservable=2)
    assert c["either"] == dict(observable=8, published=8, covered=6, valid=6, valid_unobservable=0)

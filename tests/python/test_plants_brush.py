"""Physical sanity of the second plant (roadsim.plants.brush), each against a stated threshold."""
import math

import numpy as np
import pytest

from roadsim.plants.brush import BrushParams, BrushPlant
from roadsim.scenario import DEG, KMH, Scenario, constant

STEP = 1e-3


def simulate(speed, delta, mu, duration, hold=None):
    plant = BrushPlant()
    if hold:
        plant.hold_speed(hold)
    sc = Scenario("sanity", duration, speed, delta=delta, mu=constant(mu), preset="none")
    plant.reset(sc, STEP)
    rows = []
    for _ in range(int(round(duration / STEP))):
        plant.sensors()
        plant.step(STEP)
        rows.append(plant.truth())
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


@pytest.mark.parametrize("kmh", [40, 90])
def test_steady_yaw_rate_matches_the_bicycle_model(kmh):
    # At 0.5° (a_y ≤ 1.9 m/s², tires linear) the yaw-rate gain is the linear bicycle model's
    # v/(L + K v²) with the axle cornering stiffnesses at static load. Load transfer (C_α
    # sub-linear in load) and the rear drive force shave it by < 1 %; 2 % catches a wrong
    # geometry, stiffness or sign.
    p = BrushParams()
    v, d = kmh * KMH, 0.5 * DEG
    res = simulate(v, lambda t: min(t, 1.0) * d, 1.0, 5.0)
    fzn = p.nominal_load
    c_f = 2 * p.c_alpha * (p.mass * p.gravity * p.b / p.wheelbase / 2 / fzn) ** 0.8
    c_r = 2 * p.c_alpha * (p.mass * p.gravity * p.a / p.wheelbase / 2 / fzn) ** 0.8
    k_us = p.mass / p.wheelbase * (p.b / c_f - p.a / c_r)
    assert k_us > 0.0  # front-heavy compact car: understeer
    bicycle = v * d / (p.wheelbase + k_us * v * v)
    assert abs(res["yawRate"][-1] / bicycle - 1.0) < 0.02


def test_lateral_acceleration_stays_within_the_friction_limit():
    # A 2°/s ramp to 10° at μ 0.4: the car reaches the limit (≥ 90 % of μg) and never exceeds
    # it by more than 1 % (the friction ellipse holds by construction; 1 % covers the quasi-
    # static reading of a_y from the summed tire forces during the transient).
    mu = 0.4
    res = simulate(50 * KMH, lambda t: min(2.0 * DEG * t, 10.0 * DEG), mu, 5.0)
    ay = np.max(np.abs(res["ay"]))
    assert 0.9 * mu * 9.81 <= ay <= 1.01 * mu * 9.81
    assert np.max(res["utilMax"]) <= 1.0 + 1e-9 + 0.01


def test_steering_tracks_a_step_and_a_ramp():
    # Step 0 → 4° at 50 km/h: the slew-limited reference arrives after 0.12 s; δ must be within
    # 0.05° (a tenth of the estimator's 0.42° blend band) 0.3 s later and within 0.005° at rest.
    res = simulate(50 * KMH, lambda t: 4.0 * DEG if t >= 0.5 else 0.0, 1.0, 2.0)
    t = np.arange(len(res["delta"])) * STEP
    err = np.abs(res["delta"] - 4.0 * DEG)
    assert np.max(err[t >= 0.95]) < 0.05 * DEG
    assert err[-1] < 0.005 * DEG
    # A 2°/s ramp (the calibration sweep's rate): lag below 0.05°.
    ramp = simulate(50 * KMH, lambda t: 2.0 * DEG * t, 1.0, 3.0)
    assert np.max(np.abs(ramp["delta"][500:] - ramp["deltaCommand"][500:])) < 0.05 * DEG


def test_speed_hold_keeps_vx_during_cornering():
    # With the calibration's stiff hold (20 /s) v_x stays within 0.2 % of the set speed while
    # δ ramps to 6° at μ 1.0 (a_y ≈ 7 m/s²); the plant's own loop (1.5 /s) lets it sag more.
    v = 50 * KMH
    held = simulate(v, lambda t: min(2.0 * DEG * t, 6.0 * DEG), 1.0, 4.0, hold=20.0)
    own = simulate(v, lambda t: min(2.0 * DEG * t, 6.0 * DEG), 1.0, 4.0)
    assert np.max(np.abs(held["vx"] / v - 1.0)) < 0.002
    assert np.max(np.abs(own["vx"] / v - 1.0)) > np.max(np.abs(held["vx"] / v - 1.0))


def test_rack_force_has_mu_only_near_the_peak():
    # Brush tire with μ on the peak only: at 1° (λ ≈ 0.1 at μ 1.0) μ 0.6 and 1.0 give rack
    # forces within 10 % (the trail a_c/3 is μ-independent at small slip); at 4° μ 0.6 reads
    # lower by more than 5× the estimator's rackForceResolution (40 N): the trail collapses as
    # λ → 1, so the rack method has something to identify on this plant too.
    def force(mu, deg):
        res = simulate(50 * KMH, lambda t: min(t, 1.0) * deg * DEG, mu, 4.0, hold=20.0)
        return float(np.mean(res["rackForce"][-500:]))

    assert abs(force(0.6, 1.0) / force(1.0, 1.0) - 1.0) < 0.10
    assert force(1.0, 4.0) - force(0.6, 4.0) > 200.0


def test_the_estimator_fmu_observes_this_plant(fmu_path):
    # Through the co-simulation driver with the plant's own estimator parameters, the ESO's
    # rackForce equals the plant's rack force at a held 4° within 5 N (exact sensors: the
    # observer's steady-state error is the model mismatch, which here is nil).
    from roadsim.driver import run_scenario

    plant = BrushPlant()
    sc = Scenario("eso", 5.0, 50 * KMH, delta=lambda t: min(t, 1.0) * 4.0 * DEG, mu=constant(1.0),
                  preset="none")
    res = run_scenario(fmu_path, plant, sc, STEP, plant.estimator_parameters())
    last = res.time >= 4.0
    assert math.isfinite(res.outputs["rackForce"][-1])
    assert abs(np.mean(res.outputs["rackForce"][last]) - np.mean(res.truth["rackForce"][last])) < 5.0

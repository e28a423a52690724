"""Plant sanity: the test vehicle behaves like a car before anything is judged against it.

These tests need no FMU: they drive `roadsim.VehiclePlant` directly with exact sensors.
"""

import numpy as np
import pytest

from roadsim import DEG, KMH, PlantParams, Ramp, Scenario, Sensors, Steps, VehiclePlant, constant, tire, vehicle
from roadsim.params import estimator_defaults


def simulate(plant, scenario, dt=1e-3, keys=None):
    plant.reset(scenario, dt)
    rows = []
    for _ in range(int(round(scenario.duration / dt))):
        plant.sensors()
        plant.step(dt)
        tr = plant.truth()
        rows.append({k: tr[k] for k in (keys or tr)})
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def test_shared_numbers_come_from_the_estimator_table():
    # The plant must use the estimator's Table 1/2 numbers, I_z and kinematic ratio, not copies.
    d = estimator_defaults()
    p = PlantParams.from_estimator()
    assert p.rack_to_wheel == d["rackToWheelRatio"]
    assert p.i_z == d["yawInertia"] and p.mass == d["vehicleMass"] and p.c_y == d["corneringStiffness"]


@pytest.mark.parametrize("mode", ["peak", "force"])
@pytest.mark.parametrize("speed_kmh", [50.0, 80.0])
def test_steady_cornering_matches_linear_bicycle_at_one_degree(mode, speed_kmh):
    p = PlantParams.from_estimator()
    v = speed_kmh * KMH
    res = simulate(VehiclePlant(p, mode), Scenario("bicycle", 6.0, v, Steps([(0, 0), (0.5, 1 * DEG)]),
                                                   constant(0.85), preset="none"))
    # Linear bicycle model with the plant's own axle cornering stiffness at static load
    # (force mode scales it by μ) and the plant's mean steady δ.
    fz = vehicle.static_loads(p)
    c_a = [tire.stiffness(f, p.nominal_load, p.c_x, p.c_y)[1] for f in fz]
    scale = 0.85 if mode == "force" else 1.0
    cf, cr = 2 * c_a[0] * scale, 2 * c_a[2] * scale
    mf, mr = p.mass * p.b / p.wheelbase, p.mass * p.a / p.wheelbase
    k_us = mf / cf - mr / cr
    delta = res["delta"][-500:].mean()
    r_bic = v * delta / (p.wheelbase + k_us * v * v)
    ay_bic = v * r_bic
    r_sim, ay_sim = res["yawRate"][-500:].mean(), res["ay"][-500:].mean()
    # 5 %: the brief's bound; the remaining gap is tire non-linearity and load transfer at 1°.
    assert abs(r_sim / r_bic - 1) < 0.05, (r_sim, r_bic)
    assert abs(ay_sim / ay_bic - 1) < 0.05, (ay_sim, ay_bic)
    assert abs(delta / DEG - 1) < 0.005  # the SbW position loop holds δ to 0.5 %


@pytest.mark.parametrize("mode", ["peak", "force"])
def test_tire_friction_circle_holds_for_all_slips(mode):
    p = PlantParams.from_estimator()
    kappa, alpha = np.meshgrid(np.linspace(-0.9, 2.0, 121), np.linspace(-0.6, 0.6, 121))
    for mu in (0.1, 0.32, 0.85, 1.2):
        for fz in (500.0, 4300.0, 9000.0):
            fx, fy, _, util = tire.forces(p, np.full(kappa.shape, fz), kappa, np.tan(alpha), mu, mode)
            # |F| ≤ μ F_z by construction; 1e-9 is float round-off.
            assert np.all(np.hypot(fx, fy) <= mu * fz * (1 + 1e-9))
            assert np.all(util <= 1 + 1e-9)


@pytest.mark.parametrize("mu", [0.32, 0.85])
def test_vehicle_respects_friction_circle_in_a_large_steer(mu):
    res = simulate(VehiclePlant(mode="peak"),
                   Scenario("circle", 5.0, 50 * KMH, Steps([(0, 0), (0.5, 11.11 * DEG)]), constant(mu),
                            preset="none"))
    g = PlantParams.from_estimator().gravity
    acc = np.hypot(res["ax"], res["ay"])
    # Tire forces are bounded by μ F_z; the body acceleration may exceed μ g only by the
    # aero drag (< 0.05 m/s² at 50 km/h), so 0.05 m/s² margin.
    assert acc.max() <= mu * g + 0.05
    assert res["utilMax"].max() <= 1 + 1e-9
    assert res["ay"][-1000:].mean() > 0.85 * mu * g  # and it really works at the limit
    assert abs(res["vx"][-1] - 50 * KMH) < 0.5  # the drive PI holds the speed (within 0.5 m/s)


def test_rack_force_curves_coincide_small_and_separate_large_peak_mode():
    # Fig. 4 analogue, true plant rack force at 50 km/h, slow 1 °/s sweep.
    curves = {}
    grid = np.arange(0.25, 6.01, 0.25) * DEG
    for mu in (0.2, 0.4, 0.6, 0.8, 1.0):
        res = simulate(VehiclePlant(mode="peak"),
                       Scenario("sweep", 7.0, 50 * KMH, Ramp(0.5, 0.0, 1 * DEG, 6.2 * DEG), constant(mu),
                                preset="none"), keys=["delta", "rackForce"])
        curves[mu] = np.interp(grid, res["delta"], res["rackForce"])
    resolution = estimator_defaults()["rackForceResolution"]
    small, large = grid <= 1.8 * DEG, grid >= 2.5 * DEG
    # Below ~2° the high-μ tires are in their linear range: μ = 0.8 and 1.0 are closer than the
    # estimator's rack-force resolution (not identifiable), as in the paper's Fig. 4.
    assert np.all(np.abs(curves[1.0] - curves[0.8])[small] < resolution)
    # The spread of all μ ≥ 0.4 stays within 10 % below 1° (linear range for all of them).
    tiny = grid <= 1.0 * DEG
    spread = (curves[1.0] - curves[0.4]) / curves[1.0]
    assert np.all(spread[tiny] < 0.10)
    # Above 2.5° every adjacent pair separates by more than the resolution, ordered by μ.
    for lo, hi in ((0.2, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, 1.0)):
        assert np.all((curves[hi] - curves[lo])[large] > resolution), (lo, hi)


def test_steer_step_is_a_fast_real_actuator_response():
    res = simulate(VehiclePlant(mode="peak"),
                   Scenario("step", 2.0, 50 * KMH, Steps([(0, 0), (0.5, 2.22 * DEG)]), constant(0.85),
                            preset="none"), keys=["time", "delta", "motorTorque"])
    d, t = res["delta"] / DEG, res["time"]
    p = PlantParams.from_estimator()
    assert np.abs(res["motorTorque"]).max() <= p.motor_torque_max + 1e-12  # torque limit respected
    rise = t[np.argmax(d >= 0.9 * 2.22)] - 0.5
    # Rate-limited (40 °/s: 50 ms for 2.22°) and torque-limited, yet a fast SbW: < 150 ms to 90 %.
    assert 0.04 < rise < 0.15
    assert abs(d[t > 1.5].mean() / 2.22 - 1) < 0.01  # settles within 1 %


def test_low_speed_and_standstill_are_stable():
    for v in (0.0, 1.0):
        res = simulate(VehiclePlant(mode="peak"),
                       Scenario("slow", 3.0, v, Ramp(0.2, 0.0, 5 * DEG, 15 * DEG), constant(0.85), preset="none"),
                       keys=["vx", "rackForce", "yawRate"])
        for k, arr in res.items():
            assert np.all(np.isfinite(arr)), k
        assert abs(res["vx"][-1] - v) < 0.05


def test_sensor_presets_are_reproducible_and_delayed():
    clean = {k: 0.0 for k in Sensors("sim").spec.noise}
    a, b = Sensors("hil", seed=3), Sensors("hil", seed=3)
    a.reset(1e-3), b.reset(1e-3)
    seq_a = [a.measure(clean)["motorAngle"] for _ in range(50)]
    seq_b = [b.measure(clean)["motorAngle"] for _ in range(50)]
    assert seq_a == seq_b
    # σ_θm = 2e-4 rad in the hil preset: the sample std of 50 draws is within 40 % of it.
    assert 1.2e-4 < np.std(seq_a) < 2.8e-4
    d = Sensors("hil", seed=1)
    d.reset(1e-3)
    outs = [d.measure({**clean, "vehicleSpeed": float(k)})["vehicleSpeed"] for k in range(20)]
    # 5 ms CAN delay: the sample at step k shows the clean value of step k-5 (noise σ 0.03).
    assert abs(outs[10] - 5.0) < 0.2


@pytest.mark.parametrize("shape", tire.SHAPES)
def test_resultant_curve_has_unit_slope_and_respects_the_friction_circle(shape):
    # Both curves must start at the cornering stiffness (slope 1 in normalised slip) and never
    # exceed the friction circle (F/D ≤ 1), or the attribution runs compare unlike tires.
    p = PlantParams.from_estimator()
    psi = np.linspace(0.0, 20.0, 20001)
    f = tire.resultant(psi, p.mf_c, p.mf_e, shape)
    assert abs(f[1] / psi[1] - 1.0) < 1e-3
    assert f.max() <= 1.0 + 1e-12
    assert np.all(np.isfinite(f))

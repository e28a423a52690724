"""The plant reproduces its recorded reference trajectories.

`data/plant_reference.npz` holds, for the scenarios below, every truth and sensor signal of
the plant every DECIMATE steps, recorded once from the numpy implementation of the same
equations and integrator. Regenerate only when the physics changes on purpose:

    .venv/bin/python tests/python/test_plant_reference.py --record
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

from roadsim import DEG, KMH, PlantParams, Ramp, Scenario, Steps, VehiclePlant, constant

REFERENCE = Path(__file__).with_name("data") / "plant_reference.npz"
STEP = 1e-3
DECIMATE = 20
# Tolerance per signal: |new - ref| <= rtol · max|ref| over the run + ATOL. The reference
# comes from numpy code of the same expressions; the compiled kernels round differently in the
# last ulp (4-wheel sums in another order, libm vs numpy transcendentals, a loop vs BLAS for
# W⁻¹ f), and the runs stay bit-identical until the first such rounding differs. From there
# the states agree to ~1e-9 of their range. The longitudinal slip κ = (ωR − v)/v is a
# difference of nearly equal numbers (κ ~ 1e-4): it amplifies the state differences by v/(ωR − v),
# and F_x = C_κ κ carries that into a_x, the yaw acceleration and the lagged loads. Measured
# worst cases: 1e-5 for κ and a_x (at 1 m/s), 8e-8 for every other signal; the tolerances
# leave a factor >= 10. A real change of the physics moves the signals by far more
# (test_reference_detects_a_changed_constant).
RTOL = 1e-6
RTOL_SLIP = {"kappaFL": 1e-4, "kappaRL": 1e-4, "ax": 1e-4, "in.longitudinalAcceleration": 1e-4,
             "yawAcc": 1e-4}
ATOL = 1e-12


def _split(t: float):
    """μ per wheel: uniform 0.85, then a split road (left wheels on ice), then uniform 0.5."""
    if t < 0.8:
        return 0.85
    if t < 1.8:
        return (0.2, 0.85, 0.2, 0.85)
    return 0.5


# name -> (mode, tire shape, scenario)
SCENARIOS = {
    "peak_sim_step_large": ("peak", "mf", Scenario(
        "peak_sim_step_large", 3.0, 50 * KMH, Steps([(0, 0), (0.5, 2.22 * DEG), (1.5, 11.11 * DEG)]),
        constant(0.85), preset="sim", seed=7)),
    "force_hil_low_mu": ("force", "mf", Scenario(
        "force_hil_low_mu", 3.0, 50 * KMH, Steps([(0, 0), (0.5, 2.78 * DEG), (1.8, 3.89 * DEG)]),
        constant(0.32), preset="hil", seed=7)),
    "force_dugoff": ("force", "dugoff", Scenario(
        "force_dugoff", 2.0, 50 * KMH, Steps([(0, 0), (0.3, 5.0 * DEG)]), constant(0.85),
        preset="sim", seed=3)),
    "peak_split_mu_ramp": ("peak", "mf", Scenario(
        "peak_split_mu_ramp", 3.0, 80 * KMH, Ramp(0.2, 0.0, 3 * DEG, 6 * DEG), _split, preset="none")),
    "peak_slow_full_lock": ("peak", "mf", Scenario(
        "peak_slow_full_lock", 2.0, 1.0, Ramp(0.2, 0.0, 10 * DEG, 15 * DEG), constant(0.85), preset="none")),
    "force_standstill": ("force", "mf", Scenario(
        "force_standstill", 1.0, 0.0, Ramp(0.1, 0.0, 10 * DEG, 5 * DEG), constant(0.85), preset="none")),
}


def simulate(name: str, params: PlantParams | None = None) -> dict[str, np.ndarray]:
    """Every truth signal and (as `in.<name>`) every measurement, sampled every DECIMATE steps."""
    mode, shape, sc = SCENARIOS[name]
    plant = VehiclePlant(params or PlantParams.from_estimator(tire_shape=shape), mode=mode)
    plant.reset(sc, STEP)
    rows = []
    for k in range(int(round(sc.duration / STEP))):
        meas = plant.sensors()
        if k % DECIMATE == 0:
            rows.append({**{k2: float(v) for k2, v in plant.truth().items()},
                         **{"in." + k2: float(v) for k2, v in meas.items()}})
        plant.step(STEP)
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def _deviation(run: dict, ref: dict) -> tuple[float, str]:
    """Largest tolerance-normalised deviation over all signals, and the signal it is on."""
    worst, where = 0.0, ""
    for k, r in ref.items():
        rtol = RTOL_SLIP.get(k, RTOL)
        dev = float(np.max(np.abs(run[k] - r))) / (rtol * float(np.max(np.abs(r))) + ATOL)
        if not dev <= worst:  # NaN counts as the worst
            worst, where = dev, k
    return worst, where


@pytest.fixture(scope="module")
def reference() -> dict:
    with np.load(REFERENCE) as data:
        out: dict = {}
        for key in data.files:
            name, signal = key.split("/", 1)
            out.setdefault(name, {})[signal] = data[key]
    return out


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_plant_reproduces_reference_trajectory(name, reference):
    ref = reference[name]
    run = simulate(name)
    assert sorted(run) == sorted(ref)
    worst, where = _deviation(run, ref)
    assert worst <= 1.0, f"{where} off by {worst:.3g} x tolerance"


def test_reference_detects_a_changed_constant(reference):
    # The check must be able to fail: a 0.1 % change of the caster trail (one term of the
    # rack force) moves the trajectories by far more than the tolerance.
    name = "peak_sim_step_large"
    p = PlantParams.from_estimator()
    p = dataclasses.replace(p, caster_trail=p.caster_trail * 1.001)
    worst, _ = _deviation(simulate(name, p), reference[name])
    assert worst > 100.0


def record() -> None:
    """Write REFERENCE from the current plant."""
    arrays = {f"{name}/{k}": v for name in SCENARIOS for k, v in simulate(name).items()}
    REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(REFERENCE, **arrays)
    print(f"wrote {REFERENCE} ({REFERENCE.stat().st_size / 1e3:.0f} kB, {len(arrays)} arrays)")


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        raise SystemExit(__doc__)
    record()

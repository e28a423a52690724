"""The shipped rack-force tables are exactly what `python -m roadsim.calibrate` produces."""
import json
import tempfile

import numpy as np
import pytest

from roadsim import calibrate
from roadsim.params import ROOT, estimator_defaults

TABLES = {"peak": ROOT / "resources" / "rack_table.json", "force": ROOT / "resources" / "rack_table_force.json"}
# A sample spread over the grid: standstill, the paper's 50 km/h, and the top speed.
SAMPLE = ((0, 0.2), (50, 0.4), (120, 1.0))


def load(mode):
    path = TABLES[mode]
    if not path.is_file():
        pytest.fail(f"{path} missing: run `python -m roadsim.calibrate --mode {mode} --out {path}`")
    return json.loads(path.read_text())


@pytest.mark.parametrize("mode", ["peak", "force"])
def test_table_has_the_calibration_grid(mode):
    t = load(mode)
    assert t["format"] == "road-adhesion-rack-table" and t["version"] == 1
    assert t["mu"] == list(calibrate.MUS)
    assert np.allclose(t["speeds"], [v / 3.6 for v in calibrate.SPEEDS_KMH], atol=1e-6)
    assert np.allclose(t["angles"], calibrate.ANGLES)
    f = np.array(t["force"])
    assert f.shape == (25, 5, len(calibrate.ANGLES)) and np.all(np.isfinite(f))


@pytest.mark.parametrize("mode", ["peak", "force"])
def test_committed_table_equals_the_command_output_on_a_sample(fmu_path, mode):
    t = load(mode)
    with tempfile.TemporaryDirectory() as tmp:
        boot = calibrate.bootstrap_table(tmp)
        for kmh, mu in SAMPLE:
            i, j = calibrate.SPEEDS_KMH.index(kmh), calibrate.MUS.index(mu)
            curve = calibrate.sweep(fmu_path, t["speeds"][i], mu, mode, boot)
            # Deterministic run, forces rounded to 1 mN in the file: allow 2 mN for that
            # rounding plus last-bit libm differences between machines.
            assert np.max(np.abs(curve - np.array(t["force"][i][j]))) <= 2e-3, (kmh, mu)


def test_peak_table_separates_mu_above_three_degrees_at_50_kmh():
    # The ESO-estimated curves (Fig. 4 / 11 analogue) must be usable by the inversion where the
    # segmented estimator uses them (|δ| > angleHigh = 3.2°): adjacent curves farther apart
    # than the estimator's rackForceResolution.
    t = load("peak")
    i = calibrate.SPEEDS_KMH.index(50)
    ang = np.array(t["angles"])
    f = np.array(t["force"][i])
    res = estimator_defaults()["rackForceResolution"]
    use = (ang >= np.radians(3.2)) & (ang <= np.radians(12.0))
    assert np.all(np.diff(f[:, use], axis=0) > res)


def held_rack_force(fmu_path, table_path, speed, mu, angle, mode, duration=20.0, window=5.0):
    """ESO rackForce at a held δ on the default plant (its own speed loop): δ ramped in 2 s, held,
    averaged over the last `window` s. Past the μ 0.32 peak a lightly damped yaw mode rings for
    ~10 s (force 478–555 N at 3.89°), so the hold is 20 s; the state is unique (reached from
    2° and from 8° alike within 1 N)."""
    from roadsim.driver import run_scenario
    from roadsim.plant import VehiclePlant
    from roadsim.scenario import Scenario, constant

    sc = Scenario(name="held", duration=duration, speed=speed, mu=constant(mu), preset="none",
                  delta=lambda t: min(t / 2.0, 1.0) * angle)
    res = run_scenario(fmu_path, VehiclePlant(mode=mode), sc, calibrate.STEP, {"rackTableFile": table_path})
    return float(np.mean(res.outputs["rackForce"][res.time >= duration - window]))


@pytest.mark.parametrize("mu, angle_deg", [(0.85, 2.78), (0.32, 3.89)])
def test_sweep_matches_the_held_steady_state(fmu_path, mu, angle_deg):
    # The table stands for steady cornering: at the paper's S2 angles (50 km/h, force plant) the
    # sweep must read what a held δ reads. 10 N is a quarter of rackForceResolution (40 N), the
    # spread the estimator treats as indistinguishable (at μ 0.85 40 N ≈ 0.07 in μ). The former
    # 16 s triangle sweep read +36 N (2.78°, μ 0.85: speed-loop drift, 200 Hz ESO ripple
    # aliased by the resampling) and +40 N (3.89°, μ 0.32: the slow dynamics at the tire peak);
    # the current procedure reads +0.2 N and +3 N.
    speed, angle = 50 / 3.6, np.radians(angle_deg)
    with tempfile.TemporaryDirectory() as tmp:
        boot = calibrate.bootstrap_table(tmp)
        curve = calibrate.sweep(fmu_path, speed, mu, "force", boot)
        held = held_rack_force(fmu_path, boot, speed, mu, angle, "force")
    swept = float(np.interp(angle, calibrate.ANGLES, curve))
    assert abs(swept - held) <= 10.0, (mu, angle_deg, swept, held)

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

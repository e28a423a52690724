"""Self-checks of the calibration sweep: a forced spin is truncated, reported and stored as
"no data"; a curve stable far below δ_max(v) is searched; each record check fires on the defect
it names; old table files are refused; the vehicle record."""
import json

import numpy as np
import pytest

from roadsim import calibrate as cli
from roadsim.calibration import PlantSpec, calibrate_curve, checks, table
from roadsim.calibration.sweep import ANGLES, ATTEMPTS, MAX_SWEEPS, MIN_ANGLE, STEP
from roadsim.params import fmu_defaults
from roadsim.scenario import DEG, KMH
from roadsim.sensors import SIGNALS

BRUSH = PlantSpec("roadsim.plants.brush:make")
# What a spin trips first: sideslip, its rate, v̇_y = a_y − v_x·r, or the speed.
SPIN_REASONS = {"|beta| above limit", "|dbeta/dt| above limit", "a_y inconsistent with v_x*r",
                "v_x off the set speed", "not settled at the held top"}


def test_a_forced_spin_is_truncated_and_holds_no_value_past_the_stable_angle(fmu_path):
    # 100 km/h, μ 1.0, swept to 10°: the linear-bicycle a_y would be 5 g; the rear-drive brush
    # car oversteers at the limit and spins. The sweep must stop, record why and where, and
    # store the curve only up to the top of a sweep that passed every check.
    c = calibrate_curve(BRUSH, fmu_path, 100 * KMH, 1.0, angle_max=10.0 * DEG)
    assert c.truncations, "the spin went unnoticed"
    assert c.truncations[0]["reason"] in SPIN_REASONS
    assert c.max_angle is not None and c.max_angle < c.truncations[0]["delta"]
    stored = np.array([f is not None for f in c.force])
    assert np.array_equal(stored, ANGLES <= c.max_angle + 1e-12)
    # The stored sweep itself stayed quasi-static: every margin inside its limit.
    assert c.margins["beta_max"] < checks.BETA_LIMIT
    assert c.margins["speed_error_max"] < checks.SPEED_DROP * 100 * KMH
    assert c.margins["hold_drift"] < checks.HOLD_DRIFT


def test_a_curve_stable_far_below_the_shrink_steps_is_searched(fmu_path):
    # 80 km/h, μ 0.2: the four shrinking sweeps fail down to 0.62°; the search halves (to the
    # 0.5° floor) and bisects, and stores the highest passing top, close under the lowest
    # failing one, with every other sweep listed.
    c = calibrate_curve(BRUSH, fmu_path, 80 * KMH, 0.2)
    steps = [t["step"] for t in c.truncations]
    assert steps[:ATTEMPTS] == ["shrink"] * ATTEMPTS and "bisect" in steps
    assert len(c.truncations) + 1 <= MAX_SWEEPS
    fails = [t["sweep_top"] for t in c.truncations if t["time"] is not None]
    shrunk = min(t["sweep_top"] for t in c.truncations if t["step"] == "shrink")
    assert c.max_angle is not None and MIN_ANGLE <= c.max_angle < min(fails)
    assert min(fails) - c.max_angle <= shrunk / 16 + 1e-12
    assert c.margins["hold_drift"] < checks.HOLD_DRIFT


def test_the_command_reports_truncated_sweeps_and_writes_nulls(fmu_path, tmp_path, capsys):
    # At 120 km/h the brush car is past its limit before δ_max(v) = 2.6°: the command prints the
    # truncated sweep with its reason, and the file it writes passes the version-2 rules. Its
    # vehicle record is what the sweeps ran the FMU with: the plant's estimator parameters,
    # --estimator-param over them (cgHeight: the AUKF's, it leaves rackForce as it is).
    out = tmp_path / "t.json"
    cli.main(["--plant", "roadsim.plants.brush:make", "--fmu", fmu_path, "--out", str(out),
              "--speeds", "120", "--mus", "1.0", "--processes", "1", "--report", "none",
              "--quiet", "--estimator-param", "cgHeight=0.6"])
    printed = capsys.readouterr().out
    assert "1 of 1 sweeps truncated" in printed and "120.0 km/h mu 1" in printed
    t = table.load(str(out))
    top = t["maxAngle"][0][0]
    assert top is not None and top < 2.0 * 9.81 * 2.6 / (120 * KMH) ** 2
    assert t["force"][0][0][-1] is None
    plant = BRUSH.build().estimator_parameters()
    assert t["version"] == 3
    assert t["vehicle"] == {n: (0.6 if n == "cgHeight" else plant[n]) for n in table.VEHICLE_PARAMETERS}


def test_the_vehicle_record_takes_the_fmu_default_where_nothing_sets_a_parameter(fmu_path):
    # The default plant sets no estimator parameter: its record is the FMU's defaults.
    defaults = fmu_defaults(fmu_path)
    record = table.vehicle_record(fmu_path, {"vehicleMass": 1500})
    assert record == {n: (1500.0 if n == "vehicleMass" else defaults[n]) for n in table.VEHICLE_PARAMETERS}


def _record(n=400, speed=20.0):
    inputs = {s: np.zeros(n) for s in SIGNALS}
    inputs["vehicleSpeed"][:] = speed
    inputs["frontWheelAngle"][:] = np.linspace(0.0, 0.05, n)
    return inputs, inputs["frontWheelAngle"].copy(), np.linspace(0.0, 500.0, n)


@pytest.mark.parametrize("defect, reason", [
    ("frozen", "rackForce frozen"), ("nan", "rackForce not finite"),
    ("implausible", "estimator inputs implausible (held output)"),
    ("lag", "delta not tracking its command"), ("slow", "v_x off the set speed"),
    ("beta", "|beta| above limit"), ("ay", "a_y inconsistent with v_x*r"),
])
def test_each_check_fires_on_its_defect_and_only_there(defect, reason):
    inputs, cmd, force = _record()
    assert checks.first_violation(checks.violations(inputs, cmd, force, 20.0, STEP)) is None
    k = 200
    if defect == "frozen":
        force[k:k + checks.FROZEN + 1] = force[k]  # held while δ keeps moving
    elif defect == "nan":
        force[k] = np.nan
    elif defect == "implausible":
        inputs["motorTorque"][k] = 1.5e3  # beyond the estimator's 1000 N·m plausibility limit
    elif defect == "lag":
        cmd[k:] += 0.3 * DEG
    elif defect == "slow":
        inputs["vehicleSpeed"][k:] = 20.0 * (1.0 - 1.5 * checks.SPEED_DROP)
    elif defect == "beta":
        inputs["sideslipAngle"][k:] = -0.3
    elif defect == "ay":
        inputs["lateralAcceleration"][k:] = 2.0  # with r = 0: v̇_y = 2 m/s², not quasi-static
    hit = checks.first_violation(checks.violations(inputs, cmd, force, 20.0, STEP))
    assert hit is not None and hit[1] == reason and k <= hit[0] <= k + checks.FROZEN


def test_a_version_1_table_is_refused_with_a_reason(tmp_path):
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"format": "road-adhesion-rack-table", "version": 1, "mu": [0.2, 1.0],
                                "speeds": [0.0], "angles": [0.0, 0.1], "force": [[[0, 1], [0, 2]]]}))
    with pytest.raises(table.TableError, match="version 1 .*re-calibrate"):
        table.load(str(path))


def test_a_value_past_max_angle_is_refused(tmp_path):
    t = {"format": "road-adhesion-rack-table", "version": 2, "plant": "x", "description": "",
         "mu": [0.2, 1.0], "speeds": [0.0], "angles": [0.0, 0.1], "maxAngle": [[0.05, 0.1]],
         "force": [[[0.0, 1.0], [0.0, 2.0]]]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(t))
    with pytest.raises(table.TableError, match=r"force\[0\]\[0\]"):
        table.load(str(path))

"""The shipped rack-force tables: format version 3, exactly what `python -m roadsim.calibrate`
produces, and the held steady states they stand for."""
import numpy as np
import pytest

from roadsim.calibration import MUS, SPEEDS_KMH, PlantSpec, calibrate_curve, table
from roadsim.calibration.held import held_force
from roadsim.calibration.protocol import plant_facts
from roadsim.calibration.sweep import ANGLES, sweep_limit
from roadsim.params import ROOT, estimator_defaults
from roadsim.scenario import DEG, KMH

TABLES = {
    "peak": ("rack_table.json", PlantSpec("roadsim.plants.default:make", {"mode": "peak"})),
    "force": ("rack_table_force.json", PlantSpec("roadsim.plants.default:make", {"mode": "force"})),
    "plant2": ("rack_table_plant2.json", PlantSpec("roadsim.plants.brush:make")),
    "brush-suv": ("rack_table_brush_suv.json", PlantSpec("roadsim.plants.brush:make_suv")),
}
# A sample spread over the grid: standstill, the paper's 50 km/h, high speed; on the brush
# plant a searched curve too (50 km/h, μ 0.4).
SAMPLE = {"peak": ((0, 0.2), (50, 0.4), (120, 1.0)), "force": ((50, 0.8),),
          "plant2": ((50, 1.0), (100, 0.6), (50, 0.4)), "brush-suv": ((65, 0.7),)}


def load(name):
    path = ROOT / "resources" / TABLES[name][0]
    if not path.is_file():
        pytest.fail(f"{path} missing: run `python -m roadsim.calibrate --plant {TABLES[name][1].factory} "
                    f"--out {path}`")
    return table.load(str(path))  # the version-2 and -3 rules: null exactly past each maxAngle


@pytest.mark.parametrize("name", list(TABLES))
def test_table_has_the_calibration_grid(name):
    t = load(name)
    assert t["mu"] == list(MUS)
    assert np.allclose(t["speeds"], [v / 3.6 for v in SPEEDS_KMH], atol=1e-6)
    assert np.allclose(t["angles"], ANGLES)
    assert t["plant"] and TABLES[name][1].factory in t["description"]
    # No curve claims data past the sweep range it was asked for.
    wheelbase = TABLES[name][1].build().wheelbase
    for i, v in enumerate(t["speeds"]):
        for top in t["maxAngle"][i]:
            assert top is None or top <= sweep_limit(v, wheelbase) + 1e-9


@pytest.mark.parametrize("name", list(TABLES))
def test_committed_table_equals_the_command_output_on_a_sample(fmu_path, name):
    t = load(name)
    for kmh, mu in SAMPLE[name]:
        i, j = SPEEDS_KMH.index(kmh), MUS.index(mu)
        c = calibrate_curve(TABLES[name][1], fmu_path, t["speeds"][i], mu)
        assert c.max_angle == pytest.approx(t["maxAngle"][i][j], abs=1e-12), (kmh, mu)
        got = np.array([np.nan if f is None else f for f in c.force])
        want = np.array([np.nan if f is None else f for f in t["force"][i][j]])
        assert np.array_equal(np.isnan(got), np.isnan(want)), (kmh, mu)
        # Deterministic run, forces rounded to 1 mN in the file: allow 2 mN for that
        # rounding plus last-bit libm differences between machines.
        assert np.nanmax(np.abs(got - want)) <= 2e-3, (kmh, mu)


def test_peak_table_separates_mu_above_three_degrees_at_50_kmh():
    # The ESO-estimated curves (Fig. 4 / 11 analogue) must be usable by the inversion where the
    # segmented estimator uses them (|δ| > angleHigh = 3.2°): adjacent curves with data
    # farther apart than the estimator's rackForceResolution.
    t = load("peak")
    i = SPEEDS_KMH.index(50)
    ang = np.array(t["angles"])
    f = np.array([[np.nan if x is None else x for x in c] for c in t["force"][i]])
    res = estimator_defaults()["rackForceResolution"]
    use = (ang >= np.radians(3.2)) & (ang <= np.radians(12.0))
    gaps = np.diff(f[:, use], axis=0)
    assert np.isfinite(gaps).sum() >= 0.9 * gaps.size  # most of the range has data
    assert np.all(gaps[np.isfinite(gaps)] > res)


@pytest.mark.parametrize("mu, angle_deg", [(0.85, 2.78), (0.32, 3.89)])
def test_sweep_matches_the_held_steady_state(fmu_path, mu, angle_deg):
    # The table stands for steady cornering: at the paper's S2 angles (50 km/h, force plant) the
    # sweep must read what a held δ reads. 10 N is a quarter of rackForceResolution (40 N), the
    # spread the estimator treats as indistinguishable (at μ 0.85 40 N ≈ 0.07 in μ).
    spec = TABLES["force"][1]
    speed, angle = 50 * KMH, angle_deg * DEG
    c = calibrate_curve(spec, fmu_path, speed, mu)
    held = held_force(spec, fmu_path, speed, mu, angle)
    assert held["steady"] and c.max_angle >= angle
    ok = np.array([f is not None for f in c.force])
    swept = float(np.interp(angle, ANGLES[ok], np.array([f for f in c.force if f is not None])))
    assert abs(swept - held["force"]) <= 10.0, (mu, angle_deg, swept, held)


@pytest.mark.parametrize("mu, angle_deg", [(0.6, 2.5), (0.6, 5.0), (1.0, 4.5), (1.0, 6.0)])
def test_second_plant_table_matches_held_steady_states_at_50_kmh(fmu_path, mu, angle_deg):
    # The shipped second-plant table against held steady states of that plant (its own estimator
    # parameters), within the same 10 N; μ 1.0 beyond 4°, where the rack method works.
    t = load("plant2")
    spec = TABLES["plant2"][1]
    i, j = SPEEDS_KMH.index(50), MUS.index(mu)
    angle = angle_deg * DEG
    assert t["maxAngle"][i][j] is not None and t["maxAngle"][i][j] >= angle
    held = held_force(spec, fmu_path, t["speeds"][i], mu, angle)
    assert held["steady"]
    f = t["force"][i][j]
    ok = np.array([x is not None for x in f])
    stored = float(np.interp(angle, ANGLES[ok], np.array([x for x in f if x is not None])))
    assert abs(stored - held["force"]) <= 10.0, (mu, angle_deg, stored, held)


@pytest.mark.parametrize("name", list(TABLES))
def test_table_records_the_vehicle_it_was_calibrated_for(fmu_path, name):
    # What `python -m roadsim.calibrate` writes for the plant: the FMU compares it at
    # initialization (docs/method.md#table-vehicle-record).
    spec = TABLES[name][1]
    facts = plant_facts(spec.build(), spec)
    assert load(name)["vehicle"] == table.vehicle_record(fmu_path, facts.fmu_parameters())

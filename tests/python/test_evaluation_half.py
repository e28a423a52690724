"""The robustness campaign's two halves (roadsim.robustness): the tuning half `cases()`, on which
constants are chosen, and the evaluation half `evaluation_cases()`, on which none is.

- the halves share no noise seed, speed, μ value, μ-step time or manoeuvre, and the tuning
  half is still the one of results/robustness.json;
- the evaluation manoeuvres do what they state: the slalom's a_y changes sign at every cone
  (period 2 s / v), braking in a turn decelerates at BRAKE_DECELERATION with δ held;
- the third vehicle (`brush-suv`) has the stated numbers, its estimator parameters are its
  own, and its table (`python -m roadsim.calibrate`) matches its held steady states;
- `evaluation_subset()` covers every vehicle, host step, torque input, both tables and both
  new manoeuvres.
The plant-only runs take about 0.5 s each, the held states about 1 s.
"""
import json

import numpy as np
import pytest

from roadsim import robustness as rb
from roadsim.calibration import report, table
from roadsim.calibration.protocol import PlantSpec
from roadsim.params import ROOT
from roadsim.plants import brush
from roadsim.scenario import KMH

SUV_SPEC = PlantSpec("roadsim.plants.brush:make_suv")


def _mus(roads) -> set:
    """Every μ level of a set of roads (constant or stepping)."""
    out = set()
    for r in roads:
        step = rb.mu_step(r)
        out |= {step[0], step[1]} if step else {float(r)}
    return out


def test_halves_are_disjoint():
    tune, ev = rb.cases(full=True), rb.evaluation_cases()
    assert all(rb.drivable(c) for c in ev)
    assert {c.seed for c in tune} == {rb.TUNING_SEED}
    assert not {c.seed for c in ev} & {c.seed for c in tune}
    assert not {c.speed for c in ev} & {c.speed for c in tune}
    assert not _mus({c.road for c in ev}) & _mus({c.road for c in tune})
    step_times = {rb.mu_step(r)[2] for r in {c.road for c in tune} if rb.mu_step(r)}
    assert rb.EVAL_MU_STEP_TIME not in step_times
    assert not {c.manoeuvre for c in ev} & {c.manoeuvre for c in tune}
    assert {c.plant for c in ev} - {c.plant for c in tune} == {"brush-suv"}
    assert not {c.name for c in ev} & {c.name for c in tune}
    assert len({c.name for c in ev}) == len(ev)


def test_tuning_half_is_the_committed_campaign():
    # results/robustness.json stays reproducible: the same cases under the same names.
    with open(ROOT / "results" / "robustness.json") as fh:
        names = [r["name"] for r in json.load(fh)["rows"]]
    assert names == [c.name for c in rb.cases()]


def test_evaluation_subset_covers_the_half():
    sub, names = rb.evaluation_subset(), {c.name for c in rb.evaluation_cases()}
    assert 20 <= len(sub) <= 40 and {c.name for c in sub} <= names
    assert {c.plant for c in sub} == set(rb.EVAL_PLANTS)
    assert {(c.host_step, c.torque) for c in sub if c.host_step > 1e-3} == {
        (h, tq) for h in rb.HOST_STEPS[1:] for tq in rb.TORQUES}
    assert {c.wrong_table for c in sub} == {False, True}
    assert {c.manoeuvre for c in sub} == set(rb.EVAL_MANOEUVRES)
    assert {c.road for c in sub if rb.mu_step(c.road)} == set(rb.EVAL_MU_STEPS)


def _drive(plant_name, speed, road, manoeuvre):
    """The plant alone through an evaluation case: truth time series."""
    case = rb._eval_case(plant_name, speed, road, manoeuvre)
    plant = rb.make_plant(plant_name)
    sc = rb.scenario(case, plant)
    plant.reset(sc, 1e-3)
    rows = []
    for _ in range(int(round(sc.duration / 1e-3))):
        plant.sensors()
        tr = plant.truth()
        rows.append((tr["time"], tr["vx"], tr["ay"], tr["delta"], tr["beta"]))
        plant.step(1e-3)
    return dict(zip(("t", "vx", "ay", "delta", "beta"), np.array(rows).T))


@pytest.mark.parametrize("plant", rb.EVAL_PLANTS)
@pytest.mark.parametrize("speed", [40, 95])
def test_slalom_alternates_at_every_cone(plant, speed):
    # 40 km/h: cones 18 m apart, period 3.24 s; 95 km/h: 36 m, 2.73 s.
    r = _drive(plant, speed, "0.95", "slalom")
    half_period = rb.slalom_spacing(speed * KMH) / (speed * KMH)
    man = r["t"] >= rb.MANOEUVRE_START
    sign = np.sign(r["ay"][man])
    crossings = r["t"][man][1:][np.diff(sign) != 0]
    gaps = np.diff(crossings[crossings > rb.MANOEUVRE_START + 0.5])
    assert len(gaps) >= 2, crossings
    # After the entry, every sign change follows the last one by half a period (±3 %).
    assert np.all(np.abs(gaps[1:] / half_period - 1.0) < 0.03), (gaps, half_period)
    # The stated amplitude, a_y peaks of A (π v / s)², within 15 % at 40 km/h (δ is the neutral
    # steer's: at 95 km/h the brush plants' understeer gives them 21 and 33 % less).
    peak = rb.SLALOM_AMPLITUDE * (np.pi / half_period) ** 2
    if speed == 40:
        assert abs(np.abs(r["ay"][man]).max() / peak - 1.0) < 0.15


@pytest.mark.parametrize("plant", rb.EVAL_PLANTS)
def test_brake_turn_decelerates_at_the_stated_rate_with_the_steering_held(plant):
    speed = 95
    r = _drive(plant, speed, "0.95", "brake-turn")
    t, vx, delta = r["t"], r["vx"], r["delta"]
    start = rb.MANOEUVRE_START + rb.BRAKE_START
    end = start + (1.0 - rb.BRAKE_TO) * speed * KMH / rb.BRAKE_DECELERATION
    braking = (t > start + 0.3) & (t < min(end, t[-1]) - 0.1)
    slope = np.polyfit(t[braking], vx[braking], 1)[0]
    assert slope == pytest.approx(-rb.BRAKE_DECELERATION, abs=0.15)
    turn = (t > rb.MANOEUVRE_START + 1.0) & (t < min(end, t[-1]))
    assert np.ptp(delta[turn]) < np.radians(0.02)  # δ held through the turn and the braking
    assert np.abs(vx[(t > rb.MANOEUVRE_START + 1.0) & (t < start)] - speed * KMH).max() < 0.02 * speed * KMH
    assert np.abs(r["beta"]).max() < 0.05  # no spin on the dry road


def test_third_vehicle_numbers_and_estimator_parameters():
    compact, suv = brush.BrushParams(), brush.SUV
    assert suv.mass == pytest.approx(1.3 * compact.mass, rel=0.01)
    assert suv.c_alpha == pytest.approx(0.8 * compact.c_alpha, rel=0.01)
    assert suv.rack_to_wheel != compact.rack_to_wheel
    assert suv.i_z == pytest.approx(0.9 * suv.mass * suv.a * suv.b, rel=0.02)
    params = rb.make_plant("brush-suv").estimator_parameters()
    assert params["vehicleMass"] == suv.mass and params["corneringStiffness"] == suv.c_alpha
    assert params["rackToWheelRatio"] == suv.rack_to_wheel and params["yawInertia"] == suv.i_z


def _suv_table():
    path = rb.TABLES["brush-suv"]
    if not path.is_file():
        pytest.fail(f"{path} missing: python -m roadsim.calibrate --plant {SUV_SPEC.factory} --out {path}")
    return table.load(str(path))


def test_third_vehicle_table_is_its_own():
    t = _suv_table()
    assert t["plant"] == brush.SUV_NAME and SUV_SPEC.factory in t["description"]


def test_third_vehicle_table_matches_held_steady_states(fmu_path):
    # The calibration's self-check (results/calibration/brush-suv/report.md): the table against
    # held steady states of the vehicle, here those at 50 km/h, within 10 N (a quarter of
    # rackForceResolution, as for the second plant's table in test_calibration.py).
    t = _suv_table()
    points = [p for p in report.held_points(t) if abs(t["speeds"][p[0]] - 50 * KMH) < 1e-6]
    assert len(points) == 4
    for row in report.held_check(SUV_SPEC, fmu_path, t, points, processes=1):
        assert row["steady"], row
        assert abs(row["error"]) <= 10.0, row

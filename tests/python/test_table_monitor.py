"""The table–vehicle consistency monitor through the FMU under fmpy (docs/method.md#table-monitor).

One drive per case: 1 s straight, 2 s of steady small-angle driving at 0.3° (inside the
shipped table's coincident region at 50 km/h, which ends at 0.35°), then 2 s in the rack
segment at 4°, μ 0.85, hil sensors; the plant runs at 1 ms, the host steps the FMU at 1, 5
and 20 ms, holding each sample. Each plant with its own table must never raise
`tableMismatch`, and its rack path validates. With the other's table, whose vehicle record
names the other car (docs/method.md#table-vehicle-record), the flag stands from the first
step to the last and no rack sample is valid. Without the record (unchecked) the runtime
monitor must raise it within 1 s of the small-angle driving, and no valid sample may then be
more than 10 % off: the brush plant's force is ≈ 0.7× the shipped table's (the coincident
region's test), ours is ≈ 1.3× the brush table's, whose μ 0.2 curve is missing, so only the
envelope test (a force above the saturated top curve) can see it.
"""
import functools

import numpy as np
import pytest

from roadsim.driver import run_scenario
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.plants import brush
from roadsim.robustness import TABLES
from roadsim.scenario import DEG, KMH, Scenario, Steps, constant

SMALL_FROM = 1.0
# The flag may take this long after the small-angle driving starts.
LATENCY = 1.0
TOLERANCE = 0.10
# Valid rack-segment samples the plant's own table gives at 1 ms, of the 2000 at 4°: measured
# 1410 (ours) and 1177 (brush). 500 fails a collapse to less than half of either, and is far
# from the wrong table's 0.
MIN_OWN_RACK_VALID = 500


@functools.cache
def drive(fmu_path, plant_name, host_step, table=None, table_file=None):
    """(time, tableMismatch, valid samples > 10 % off, valid rack-segment samples); `table`
    names a campaign table, `table_file` any table file (it wins)."""
    if plant_name == "brush":
        plant = brush.make()
        params = dict(plant.estimator_parameters())
    else:
        plant = VehiclePlant(PlantParams.from_estimator(), mode="peak")
        params = {}
    if table is not None:
        params["rackTableFile"] = str(TABLES[table])
    if table_file is not None:
        params["rackTableFile"] = table_file
    delta = Steps([(0.0, 0.0), (SMALL_FROM, 0.3 * DEG), (3.0, 4.0 * DEG)])
    sc = Scenario("table-monitor", 5.0, 50 * KMH, delta, constant(0.85), preset="hil", seed=3)
    res = run_scenario(fmu_path, plant, sc, step=1e-3, parameters=params, host_step=host_step)
    t, o = res.time, res.outputs
    flag = o["tableMismatch"] > 0.5
    valid = o["valid"] > 0.5
    off = np.abs(o["mu"] - res.truth["mu"]) / res.truth["mu"] > TOLERANCE
    rack = np.rint(o["segment"]).astype(int) == 2
    return t, flag, valid & off, valid & rack


@pytest.mark.parametrize("host_step", [1e-3, 5e-3, 20e-3])
@pytest.mark.parametrize("plant", ["ours", "brush"])
def test_own_table_is_never_flagged(fmu_path, host_step, plant):
    _, flag, _, _ = drive(fmu_path, plant, host_step, plant if plant == "brush" else None)
    assert not flag.any(), f"{plant}: flag raised on {flag.sum()} samples at host step {host_step}"


@pytest.mark.parametrize("plant,table", [("brush", None), ("ours", "brush")])
def test_another_cars_table_is_flagged_from_the_first_step_and_never_valid(fmu_path, plant, table):
    # Its vehicle record differs from the plant's parameters. The own table's run of the same
    # drive validates the rack path: the wrong table's zero is the record's, not the drive's.
    _, flag, bad, rack_valid = drive(fmu_path, plant, 1e-3, table)
    assert flag.all(), f"flag down on {(~flag).sum()} samples"
    assert rack_valid.sum() == 0 and bad.sum() == 0, (rack_valid.sum(), bad.sum())
    _, _, _, own = drive(fmu_path, plant, 1e-3, plant if plant == "brush" else None)
    assert own.sum() >= MIN_OWN_RACK_VALID, f"own table: {own.sum()} valid rack samples"


@pytest.mark.parametrize("plant,table", [("brush", "ours"), ("ours", "brush")])
def test_another_cars_unchecked_table_is_flagged_within_1_s(fmu_path, unchecked_tables, plant, table):
    # Without the record the table is unchecked, exactly as before the record: the runtime
    # monitor alone must find it.
    t, flag, bad, _ = drive(fmu_path, plant, 1e-3, table_file=unchecked_tables[table])
    assert flag.any(), "wrong table never flagged"
    first = t[flag][0]
    assert SMALL_FROM < first <= SMALL_FROM + LATENCY, f"flagged at {first} s"
    # Once raised it holds through the rack segment (no evidence there), and no valid
    # sample is more than 10 % off after it.
    assert flag[t >= first].all()
    assert bad[t >= first].sum() == 0


@pytest.mark.parametrize("host_step", [5e-3, 20e-3])
def test_another_cars_table_is_never_valid_off_at_slow_host_steps(fmu_path, unchecked_tables, host_step):
    # Before the ESO allowed for the held torque (docs/method.md#held-input) it was not
    # quasi-static at these host steps in this drive, so the rack μ had no support; now it can
    # be, and the wrong table must still give no valid sample > 10 % off (0 at 5 and 20 ms):
    # recorded, it is flagged throughout; unchecked, the runtime monitor must keep it off.
    _, flag, bad, _ = drive(fmu_path, "brush", host_step)
    assert flag.all() and bad.sum() == 0, f"{bad.sum()} valid samples > 10 % off at host step {host_step}"
    _, _, bad, _ = drive(fmu_path, "brush", host_step, table_file=unchecked_tables["ours"])
    assert bad.sum() == 0, f"unchecked: {bad.sum()} valid samples > 10 % off at host step {host_step}"

"""The table–vehicle consistency monitor through the FMU under fmpy (docs/method.md#table-monitor).

One drive per case: 1 s straight, 2 s of steady small-angle driving at 0.3° (inside the
shipped table's coincident region at 50 km/h, which ends at 0.35°), then 2 s in the rack
segment at 4°, μ 0.85, hil sensors; the plant runs at 1 ms, the host steps the FMU at 1, 5
and 20 ms, holding each sample. Our plant with its own (shipped) table must never raise
`tableMismatch`; the brush plant (its rack force is ≈ 0.7× the shipped table's at small δ)
with the shipped table must raise it within 1 s of the small-angle driving, and no valid
sample may then be more than 10 % off.
"""
import numpy as np
import pytest

from roadsim.driver import run_scenario
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.plants import brush
from roadsim.scenario import DEG, KMH, Scenario, Steps, constant

SMALL_FROM = 1.0
# The flag may take this long after the small-angle driving starts.
LATENCY = 1.0
TOLERANCE = 0.10


def drive(fmu_path, plant_name, host_step):
    if plant_name == "brush":
        plant = brush.make()
        params = dict(plant.estimator_parameters())
    else:
        plant = VehiclePlant(PlantParams.from_estimator(), mode="peak")
        params = {}
    delta = Steps([(0.0, 0.0), (SMALL_FROM, 0.3 * DEG), (3.0, 4.0 * DEG)])
    sc = Scenario("table-monitor", 5.0, 50 * KMH, delta, constant(0.85), preset="hil", seed=3)
    res = run_scenario(fmu_path, plant, sc, step=1e-3, parameters=params, host_step=host_step)
    t, o = res.time, res.outputs
    flag = o["tableMismatch"] > 0.5
    valid = o["valid"] > 0.5
    off = np.abs(o["mu"] - res.truth["mu"]) / res.truth["mu"] > TOLERANCE
    return t, flag, valid & off


@pytest.mark.parametrize("host_step", [1e-3, 5e-3, 20e-3])
def test_own_table_is_never_flagged(fmu_path, host_step):
    _, flag, _ = drive(fmu_path, "ours", host_step)
    assert not flag.any(), f"flag raised on {flag.sum()} samples at host step {host_step}"


def test_another_cars_table_is_flagged_within_1_s(fmu_path):
    t, flag, bad = drive(fmu_path, "brush", 1e-3)
    assert flag.any(), "wrong table never flagged"
    first = t[flag][0]
    assert SMALL_FROM < first <= SMALL_FROM + LATENCY, f"flagged at {first} s"
    # Once raised it holds through the rack segment (no evidence there), and no valid
    # sample is more than 10 % off after it.
    assert flag[t >= first].all()
    assert bad[t >= first].sum() == 0


@pytest.mark.parametrize("host_step", [5e-3, 20e-3])
def test_another_cars_table_is_never_valid_off_at_slow_host_steps(fmu_path, host_step):
    # At these host steps the ESO is not quasi-static in this drive (its running innovation
    # stays above rackQuasiStaticInnovation), so the monitor has no evidence and the rack μ
    # no support; the wrong table must still give no valid sample > 10 % off.
    _, _, bad = drive(fmu_path, "brush", host_step)
    assert bad.sum() == 0, f"{bad.sum()} valid samples > 10 % off at host step {host_step}"

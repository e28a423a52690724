"""A step of the road's μ on each path: past the stated detection window
(`roadsim.robustness.DETECTION_WINDOW`, 0.1 s) no valid sample is more than 10 % off, and
the path still validates (docs/method.md#mu-change, #mu-change-measured)."""
import dataclasses

import numpy as np
import pytest

from roadsim import paper
from roadsim import robustness as rb
from roadsim.driver import run_scenario
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.scenario import DEG, KMH, Scenario, Steps

WINDOW = rb.DETECTION_WINDOW
# The AUKF run's μ step [s]: 3 s after its steering step, as the campaign's is after the
# manoeuvre starts (rb.MU_STEP_TIME).
AUKF_STEP = 4.0


def window_and_shares(res, segment, step):
    """(last valid sample > 10 % off after the step, in s after it (0: none); valid > 10 % off
    outside the window; valid share of `segment` in the second before the step and from the
    window's end to the end of the run)."""
    t, o, mu = res.time, res.outputs, res.truth["mu"]
    valid = o["valid"] > 0.5
    bad = valid & (np.abs(o["mu"] - mu) / mu > rb.TOLERANCE)
    after = t >= step
    last = float(t[bad & after][-1] - step) if (bad & after).any() else 0.0
    outside = int((bad & ~(after & (t < step + WINDOW))).sum())
    on = o["segment"] == segment
    before = (t > step - 1.0) & (t < step)
    late = t >= step + WINDOW
    return last, outside, float(valid[before & on].mean()), float(valid[late & on].mean())


# The drop's low road. The campaign's 0.2 is where, at its 5 m/s² level (10.9°), the force
# barely changes with μ (the 0.2 and 0.3 curves 110 N apart): its rack σ is 7 % of μ and
# nothing validates there. 0.3 (0.3 and 0.4 curves 190 N apart: σ 2.6 %) is a road the rack
# resolves at that angle.
DROP_TO = 0.3


@pytest.mark.parametrize("road", ["drop", "rise"])
def test_rack_path_mu_step(fmu_path, road):
    # Our plant, 30 km/h, the campaign's steps: 2 m/s² (4.3° of steering, the rack segment),
    # then 5 m/s² from 6.5 s; μ 0.85 → 0.3 or 0.2 → 0.85 3 s into it (rb.MU_STEP_TIME), hil.
    case = rb.Case("ours", 30, road, "steps", "hil")
    plant = rb.make_plant(case.plant)
    scenario = rb.scenario(case, plant)
    if road == "drop":
        scenario = dataclasses.replace(scenario, mu=lambda t: 0.85 if t < rb.MU_STEP_TIME else DROP_TO)
    res = run_scenario(fmu_path, plant, scenario, 1e-3, rb.fmu_parameters(case, plant))
    last, outside, _, after = window_and_shares(res, 2, rb.MU_STEP_TIME)
    # The promise: past the window, not one valid sample more than 10 % off (before the
    # μ-change tests the rise run had 40, at μ 0.2 before the step).
    assert outside == 0 and last <= WINDOW, (last, outside)
    # The jump test restarts the mean within ≈ 10 ms (measured: no valid sample off after
    # the step, drop or rise); 30 ms leaves margin, and the lagging mean's 97 ms fails it.
    assert last <= 0.03, last
    # Not bought with silence: the rack is valid on the new road (measured 86 % of the
    # samples after the window on 0.3, 78 % on 0.85; the steady-cornering test holds off the
    # car's settling, and at 0.85 and 4.3° its σ is above the limit before the step).
    assert after > 0.3, after


@pytest.mark.parametrize("preset", ["sim", "hil"])
def test_aukf_path_mu_step(fmu_path, preset):
    # Force plant (μ scales the whole curve), 50 km/h, S1's small level 2.22° (the AUKF
    # segment), μ 0.85 → 0.6 at 4 s: the AUKF must let go of 0.85 within the window.
    sc = Scenario(name=f"aukf_mu_step_{preset}", duration=6.0, speed=50 * KMH,
                  delta=Steps([(0.0, 0.0), (1.0, 2.22 * DEG)]),
                  mu=lambda t: 0.85 if t < AUKF_STEP else 0.6, preset=preset, seed=7)
    plant = VehiclePlant(PlantParams.from_estimator(), mode="force")
    res = run_scenario(fmu_path, plant, sc, 1e-3, paper.setup("force"))
    last, outside, before, _ = window_and_shares(res, 0, AUKF_STEP)
    # Measured 6 ms (sim) and 10 ms (hil) to the last valid sample > 10 % off (before the
    # μ-change tests: 37 and 41 ms, and 7 valid samples off before the step in hil); the
    # window allows 0.1 s.
    assert outside == 0 and last <= WINDOW, (last, outside)
    # The AUKF was valid on the dry road (measured 100 % sim, 96 % hil); on 0.6 at this
    # utilisation its tire-model bound keeps it invalid.
    assert before > 0.8, before

"""`muLowerBound` keeps its promise: the road grips at least what the car uses.

Runs of both plants that take the tires to the limit and past it (μ 0.2 at 80 km/h, where the
campaign's steps ask for 2 and 5 m/s², beyond μg), a μ drop in a sine, and a 20 ms host step.
The bound is the mean specific force of the last 50 ms less 5σ of its noise, the bias limit
and, while braking, the drag's share (docs/method.md#mu-lower-bound): it may pass μ only by
noise, with probability 3·10⁻⁷ a sample, so over these runs' 10⁵ samples not at all, and it
may pass it within the 0.1 s after a μ drop, while its window still holds the old road.
"""
import numpy as np
import pytest

from roadsim import robustness as rb
from roadsim.driver import run_scenario

CASES = [
    ("ours", 80, "0.2", "steps", 1e-3),
    ("brush", 80, "0.2", "steps", 1e-3),
    ("ours", 80, "drop", "sine", 1e-3),
    ("brush", 30, "drop", "steps", 1e-3),
    ("ours", 110, "0.5", "dlc", 20e-3),
]
# At the limit the tires use nearly all of μ: on μ 0.2 the brush tire saturates outright, and
# the Magic-Formula car slides at its peak. The allowances (5σ of a 50-sample mean of 0.05
# m/s² noise, 0.05 m/s² bias) are 0.009 of g; 0.8 μ leaves room for a peak the car passes
# only briefly and fails a bound that has lost a fifth of the grip in use.
USEFUL_SHARE = 0.8


def _run(fmu_path, plant_name, speed, road, manoeuvre, host_step):
    case = rb.Case(plant_name, speed, road, manoeuvre, "hil", host_step)
    plant = rb.make_plant(plant_name)
    res = run_scenario(fmu_path, plant, rb.scenario(case, plant), 1e-3,
                       rb.fmu_parameters(case, plant), host_step=host_step)
    t = res.time
    outside = np.ones_like(t, dtype=bool)
    if road in rb.MU_STEPS:
        outside = ~((t >= rb.MU_STEP_TIME) & (t < rb.MU_STEP_TIME + rb.DETECTION_WINDOW))
    return res.outputs["muLowerBound"], res.truth["mu"], outside


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}_{c[1]}kmh_{c[2]}_{c[3]}_h{c[4] * 1e3:g}ms")
def test_the_bound_never_passes_the_road(fmu_path, case):
    bound, mu, outside = _run(fmu_path, *case)
    over = bound[outside] - mu[outside]
    assert over.max() < 0.0, f"muLowerBound passed μ by {over.max():.4f} at {np.argmax(over)}"


@pytest.mark.parametrize("plant_name", ["ours", "brush"])
def test_at_the_limit_the_bound_proves_most_of_the_grip(fmu_path, plant_name):
    bound, mu, _ = _run(fmu_path, plant_name, 80, "0.2", "steps", 1e-3)
    assert bound.max() >= USEFUL_SHARE * 0.2, f"largest bound {bound.max():.3f} on μ 0.2"

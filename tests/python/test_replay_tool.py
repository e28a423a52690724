"""tools/replay: recorded plant inputs replayed through FMUs, every output compared bit by bit.

Bounded: 2.5 s of one paper case (S1, μ 0.32, hil, force plant), at 1 ms and 5 ms, and 2 s of
one campaign case (the brush plant on our table at a 5 ms host with the torque as the interval
mean) through the command line. `RAE_BASELINE_FMU=path` also compares the FMU under test with
that build on the same inputs.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from roadsim import paper, robustness
from roadsim.sensors import SIGNALS

ROOT = Path(__file__).resolve().parents[2]
CASE = paper.Case("S1", 0.32, "hil", 1, "force")
SECONDS = 2.5  # 1 s straight, then 1.5 s of the 2.22° level (the AUKF updating)
# A held host step, the interval-mean torque, the other plant and the other plant's table at once.
CAMPAIGN_CASE = robustness.Case("brush", 30, "0.5", "steps", "hil", 5e-3, "ours", "mean")
CAMPAIGN_SECONDS = 2.0  # 1 s straight, 1 s of the lead-in curve


def _load_tool():
    spec = importlib.util.spec_from_file_location("replay", ROOT / "tools" / "replay" / "replay.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


replay = _load_tool()


@pytest.fixture(scope="module")
def inputs() -> np.ndarray:
    return replay.record_case(CASE, duration=SECONDS)


def test_two_instances_are_bit_identical_and_a_tiny_input_change_is_found(fmu_path, inputs):
    a = replay.run(fmu_path, CASE, inputs, 0.001)
    b = replay.run(fmu_path, CASE, inputs, 0.001)
    same = replay.differences(a, b)
    assert same["steps"] == 2500 and same["differing_steps"] == 0, same
    # One lateral-acceleration sample changed by 1e-12 relative at t = 2 s, where the AUKF
    # updates: the comparison must see it from that step on, and not before.
    perturbed = inputs.copy()
    perturbed[2000, SIGNALS.index("lateralAcceleration")] *= 1 + 1e-12
    d = replay.differences(a, replay.run(fmu_path, CASE, perturbed, 0.001))
    assert d["first_step"] == 2000 and d["differing_steps"] > 0, d


def test_host_step_replays_every_nth_sample(fmu_path, inputs):
    out = replay.run(fmu_path, CASE, inputs, 0.005)
    assert out.shape[0] == 500  # 2.5 s at 5 ms
    assert np.isfinite(out).all()
    with pytest.raises(ValueError):
        replay.run(fmu_path, CASE, inputs, 0.0015)  # not a whole number of 1 ms samples


@pytest.mark.skipif(not os.environ.get("RAE_BASELINE_FMU"), reason="RAE_BASELINE_FMU not set")
def test_outputs_are_bit_identical_to_the_baseline_build(fmu_path, inputs):
    base = replay.run(os.environ["RAE_BASELINE_FMU"], CASE, inputs, 0.001)
    d = replay.differences(base, replay.run(fmu_path, CASE, inputs, 0.001))
    assert d["differing_steps"] == 0, d


def test_the_default_campaign_subset_covers_what_it_promises():
    subset = replay.campaign_subset()
    assert len(subset) == len(set(subset)) == 28
    assert set(subset) <= set(robustness.cases(("ours", "brush")))
    assert {c.plant for c in subset} == {"ours", "brush"}
    assert {(c.host_step, c.torque) for c in subset} >= {
        (h, t) for h in robustness.HOST_STEPS[1:] for t in robustness.TORQUES} | {(1e-3, "sample")}
    assert {c.plant for c in subset if c.wrong_table} == {"ours", "brush"}
    assert {c.sensors for c in subset} == {"hil", "hil3x", "sim"}
    assert {c.road for c in subset} >= set(robustness.MU_STEPS)
    assert replay.campaign_cases([CAMPAIGN_CASE.name]) == [CAMPAIGN_CASE]


def test_a_campaign_replay_is_the_run_itself_and_a_difference_is_found(fmu_path, tmp_path):
    """Recorded and replayed through the command line: the same FMU twice is bit-identical, and
    the replay is `run_scenario`'s own run of the case (inputs and every output at each doStep);
    a parameter set on B only, and a perturbed recording, must both be seen."""
    out = str(tmp_path)
    assert replay.main(["record", "--campaign", "--match", CAMPAIGN_CASE.name,
                        "--duration", str(CAMPAIGN_SECONDS), "--out", out]) == 0
    case, inputs = replay.load_recording(tmp_path / f"{CAMPAIGN_CASE.name}.npz")
    assert case == CAMPAIGN_CASE and inputs.shape == (2000, len(SIGNALS))
    compare = ["compare", "--fmu-a", fmu_path, "--fmu-b", fmu_path, "--recordings", out]
    assert replay.main(compare) == 0
    assert replay.main(["check", "--fmu", fmu_path, "--recordings", out]) == 0
    d = replay.against_run(fmu_path, case, inputs)
    assert d["inputs"] == 0 and d["outputs"]["steps"] == 400 and d["outputs"]["differing_steps"] == 0, d
    # The case's own parameters are used: replaying without motorTorqueIntervalMean differs.
    assert replay.feeding(case)[0]["motorTorqueIntervalMean"] is True
    assert replay.main(compare + ["--set-b", "motorTorqueIntervalMean=false"]) == 1
    assert replay.main(compare + ["--set-b", "muInitial=0.7"]) == 1
    # One motor-torque sample changed by 1e-12 relative at t = 1.498 s, inside the mean of the
    # 5 ms interval that doStep 300 (sample 1500) hands: no longer the run, and not before then
    # (the rack force moves from the output after doStep 301 on).
    perturbed = inputs.copy()
    perturbed[1498, SIGNALS.index("motorTorque")] *= 1 + 1e-12
    d = replay.against_run(fmu_path, case, perturbed)
    assert d["inputs"] == 1 and d["outputs"]["differing_steps"] > 0, d
    assert 300 <= d["outputs"]["first_step"] <= 301, d
    with pytest.raises(ValueError):
        replay.run(fmu_path, case, inputs, 0.001)  # a campaign case runs at its own host step

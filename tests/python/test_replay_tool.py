"""tools/replay: recorded plant inputs replayed through FMUs, every output compared bit by bit.

Bounded: 2.5 s of one paper case (S1, μ 0.32, hil, force plant), at 1 ms and 5 ms.
`RAE_BASELINE_FMU=path` also compares the FMU under test with that build on the same inputs.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from roadsim import paper
from roadsim.sensors import SIGNALS

ROOT = Path(__file__).resolve().parents[2]
CASE = paper.Case("S1", 0.32, "hil", 1, "force")
SECONDS = 2.5  # 1 s straight, then 1.5 s of the 2.22° level (the AUKF updating)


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

"""A bounded subset of the robustness campaign (examples/robustness_campaign.py, roadsim.robustness):
each of the campaign's criteria on a few runs of both plants, about 1 s of CPU per run.

- `valid` keeps its promise: no valid sample more than 10 % off (outside the 0.1 s detection
  window after a μ step), on both plants, at host steps of 1 and 5 ms, after a μ drop, and with
  the other plant's table;
- it does not buy that by never validating: a minimum valid share where the 1 ms run validates,
  and the 5 ms run's valid share within 10 points of it (host-step agreement);
- a wrong table raises `tableMismatch` within 1 s of small-angle driving.
"""
import math

import pytest

from roadsim import robustness as rb

# 30 km/h, 2 then 5 m/s² (4.3° then 10.8° of steering on our plant): both levels are the rack
# segment, held 3.5 s each; the dry road is where both plants' rack paths validate today.
STEPS = dict(speed=30, road="0.85", manoeuvre="steps")
# Minimum valid share of the 1 ms run. The rack path can validate only while the rack is
# quasi-static and the ESO settled: 6.9 s of the 8 s run are steering, less the car's own
# transient, the ESO settling and the rack mean's minimum span after each step; our plant gives
# 38.6 % and the brush plant 35.1 % (results/robustness.md). 25 % fails a collapse of a third.
MIN_VALID_SHARE = 0.25
# Criteria the FMU does not meet yet, (test, plant) -> the measured shortfall: strict xfail,
# so a fix that meets one fails here until its entry goes.
KNOWN = {
    ("test_host_step_5ms_valid_share_agrees_with_1ms", "ours"): "valid share 0.0 % at 5 ms, 38.6 % at 1 ms",
    ("test_host_step_5ms_valid_share_agrees_with_1ms", "brush"): "valid share 0.0 % at 5 ms, 35.1 % at 1 ms",
    ("test_wrong_table_is_flagged_within_1s", "ours"): "tableMismatch rises at 2.096 s",
    ("test_wrong_table_is_never_more_than_10_percent_off", "brush"): "2933 valid samples more than 10 % off",
    ("test_wrong_table_is_flagged_within_1s", "brush"): "tableMismatch never rises",
}


def _run(fmu_path, plant, host_step=1e-3, table=None, **case):
    case = {**STEPS, **case}
    row = rb.run(rb.Case(plant, case["speed"], case["road"], case["manoeuvre"], "hil", host_step, table),
                 fmu_path)
    assert "error" not in row, f"{row['name']}: {row.get('error')}"
    return row


def _show(row) -> str:
    keys = ("valid_share", "violations", "in_window", "worst", "violations_by_segment", "mismatch_time")
    return f"{row['name']}: " + ", ".join(f"{k} {row[k]}" for k in keys if k in row)


@pytest.fixture(scope="module", params=["ours", "brush"])
def plant(request):
    if request.param not in rb.available_plants():
        pytest.fail(f"plant {request.param} has no table {rb.TABLES[request.param]}")
    return request.param


@pytest.fixture(scope="module")
def one_ms(fmu_path, plant):
    return _run(fmu_path, plant)


@pytest.fixture(scope="module")
def five_ms(fmu_path, plant):
    return _run(fmu_path, plant, host_step=5e-3)


@pytest.fixture(scope="module")
def wrong_table(fmu_path, plant):
    # 50 km/h: the 2 m/s² level is 2.3° (our plant), small-angle driving from 1 s on.
    return _run(fmu_path, plant, table=next(p for p in ("ours", "brush") if p != plant), speed=50)


@pytest.fixture(autouse=True)
def _known(request):
    """Marks the criteria the FMU does not meet yet as strict xfail (see KNOWN)."""
    plant = request.node.callspec.params.get("plant") if hasattr(request.node, "callspec") else None
    reason = KNOWN.get((request.node.originalname, plant))
    if reason:
        request.applymarker(pytest.mark.xfail(reason=reason, strict=True))


def test_valid_is_never_more_than_10_percent_off(one_ms):
    # The promise of `valid` is exact: not one valid sample more than 10 % off.
    assert one_ms["violations"] == 0, _show(one_ms)


def test_valid_share_does_not_collapse(one_ms):
    assert one_ms["valid_share"] >= MIN_VALID_SHARE, _show(one_ms)


def test_host_step_5ms_is_never_more_than_10_percent_off(five_ms):
    assert five_ms["violations"] == 0, _show(five_ms)


def test_host_step_5ms_valid_share_agrees_with_1ms(five_ms, one_ms):
    # The agreement limit: valid share within 10 points of the 1 ms run. A 5 ms run that
    # validates nothing passes the test above.
    assert abs(five_ms["valid_share"] - one_ms["valid_share"]) * 100 <= rb.AGREE_VALID, (_show(five_ms), _show(one_ms))


def test_mu_drop_outside_the_detection_window(fmu_path, plant):
    # μ 0.85 → 0.2 at 4 s, during the 2 m/s² level (which exceeds 0.2 g: the car slides).
    row = _run(fmu_path, plant, road="drop")
    assert row["violations"] == 0, _show(row)


def test_wrong_table_is_never_more_than_10_percent_off(wrong_table):
    assert wrong_table["violations"] == 0, _show(wrong_table)


def test_wrong_table_is_flagged_within_1s(wrong_table):
    assert "mismatch_time" in wrong_table, "the FMU has no tableMismatch output"
    # Within 1 s of small-angle driving: steering starts at 1 s.
    t = wrong_table["mismatch_time"]
    assert not math.isnan(t) and t <= 2.0, _show(wrong_table)

"""A bounded subset of the robustness campaign (examples/robustness_campaign.py, roadsim.robustness):
each of the campaign's criteria on a few runs of both plants, about 1 s of CPU per run.

- `valid` keeps its promise: no valid sample more than 10 % off (outside the 0.1 s detection
  window after a μ step), on both plants, at host steps of 1 and 5 ms, after a μ drop, on roads
  between the table's curves and below its lowest, and with the other plant's table at 1 and
  2 ms;
- it does not buy that by never validating: a minimum valid share where the 1 ms run validates,
  and the 2 and 5 ms runs' valid shares within 10 points of it (host-step agreement);
- the other plant's table, whose vehicle record names the other car
  (docs/method.md#table-vehicle-record), raises `tableMismatch` from the first sample to the
  last, and its rack path validates nothing where the plant's own table validates it;
- with the motor torque handed as its interval mean (`motorTorqueIntervalMean`), the 2, 5, 10
  and 20 ms runs agree with 1 ms, and so does a μ rise at 10 ms; the 20 ms run on a 0.2
  road and the other plant's table without its record (unchecked: the runtime monitor alone)
  at 2 ms are never more than 10 % off, and that table is flagged at 5 ms, and at 20 ms within
  1 s of small-angle driving.
"""
import math

import pytest

from roadsim import robustness as rb

# 30 km/h: the lead-in (2 s at 0.3 m/s² from 1 s), then 2 and 5 m/s² (4.3° then 10.8° of
# steering on our plant), 3.5 s each: both levels are the rack segment; the dry road is where
# both plants' rack paths validate today.
STEPS = dict(speed=30, road="0.85", manoeuvre="steps")
# Minimum valid share of the 1 ms run. The rack path validates only at the 5 m/s² level, once
# the rack is quasi-static, the ESO settled and the rack mean spans its 0.1 s: our plant gives
# 30.3 % of the 10 s run and the brush plant 28.2 % (3.0 s and 2.8 s of the level's 3.5 s;
# moving the same steps 2 s later in the noise realisation moved the brush plant's by 0.35 s).
# 15 % fails a collapse to half of either plant's.
MIN_VALID_SHARE = 0.15
# Valid rack-segment samples of the 50 km/h steps with the plant's own table at 1 ms: measured
# 3175 (ours) and 2556 (brush) of the 10 s run. 1000 fails a collapse to less than half of
# either, and is far from the wrong table's 0.
MIN_OWN_RACK_VALID = 1000
# Criteria the FMU does not meet yet, (test, plant) -> the measured shortfall: strict xfail,
# so a fix that meets one fails here until its entry goes.
KNOWN = {
    ("test_host_step_5ms_valid_share_agrees_with_1ms", "ours"): "valid share 0.0 % at 5 ms, 30.3 % at 1 ms",
    ("test_host_step_5ms_valid_share_agrees_with_1ms", "brush"): "valid share 0.0 % at 5 ms, 28.2 % at 1 ms",
    ("test_host_step_2ms_valid_share_agrees_with_1ms", "brush"): "valid share 0.0 % at 2 ms, 28.2 % at 1 ms",
}


def _run(fmu_path, plant, host_step=1e-3, table=None, torque="sample", tables=None, **case):
    case = {**STEPS, **case}
    row = rb.run(rb.Case(plant, case["speed"], case["road"], case["manoeuvre"], "hil", host_step, table,
                         torque), fmu_path, tables)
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
def two_ms(fmu_path, plant):
    return _run(fmu_path, plant, host_step=2e-3)


@pytest.fixture(scope="module")
def mean_torque(fmu_path, plant):
    """The 2, 5, 10 and 20 ms runs with the torque handed as its interval mean."""
    return [_run(fmu_path, plant, host_step=h, torque="mean") for h in (2e-3, 5e-3, 10e-3, 20e-3)]


def _other(plant: str) -> str:
    return next(p for p in ("ours", "brush") if p != plant)


@pytest.fixture(scope="module")
def wrong_table_2ms(fmu_path, plant):
    # At 2 ms the held torque's noise leaves the runtime monitor too weak to flag our table on
    # the brush plant within this lead-in; trusted unchecked, it gave 2,992 valid samples more
    # than 10 % off here. The vehicle record flags it from the first sample.
    return _run(fmu_path, plant, host_step=2e-3, table=_other(plant), speed=50)


@pytest.fixture(scope="module")
def wrong_table(fmu_path, plant):
    # 50 km/h: small-angle driving (the lead-in, 0.3 m/s², 0.35° on our plant) from 1 s on.
    return _run(fmu_path, plant, table=_other(plant), speed=50)


@pytest.fixture(scope="module")
def own_table_50(fmu_path, plant):
    # The wrong-table drive with the plant's own table: it validates the rack path.
    return _run(fmu_path, plant, speed=50)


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


def test_host_step_2ms_valid_share_agrees_with_1ms(two_ms, one_ms):
    assert abs(two_ms["valid_share"] - one_ms["valid_share"]) * 100 <= rb.AGREE_VALID, (_show(two_ms), _show(one_ms))


def test_mu_drop_outside_the_detection_window(fmu_path, plant):
    # μ 0.85 → 0.2 at 6 s, during the 2 m/s² level (which exceeds 0.2 g: the car slides).
    row = _run(fmu_path, plant, road="drop")
    assert row["violations"] == 0, _show(row)


# Roads off the table's curves (0.2, 0.3, ..., 1.0); the grid roads above sit on them but
# for 0.85. A table is exact only on its curves. With curves 0.2 apart our plant's
# μ 0.25 road here gave 516 valid samples up to 11 % off: where the trail recovers with μ the
# force between two curves is not the cubic through them. The brush plant validates at 30 km/h
# only from μ 0.5 up, so its road is midway between 0.6 and 0.7. Measured: ours 43.5 % valid,
# worst valid sample 4.6 % off; brush 27.8 %, 2.3 %.
BETWEEN_CURVES = {"ours": "0.25", "brush": "0.65"}


def test_a_road_between_the_tables_curves_is_never_more_than_10_percent_off(fmu_path, plant):
    row = _run(fmu_path, plant, road=BETWEEN_CURVES[plant])
    assert row["violations"] == 0, _show(row)
    assert row["valid_share"] >= MIN_VALID_SHARE, _show(row)


def test_a_road_below_the_tables_lowest_curve_is_never_more_than_10_percent_off(fmu_path, plant):
    # Below the lowest curve (0.2) μ is extrapolated along a curve no calibration saw: our
    # plant gave 3,143 valid samples up to 16 % off here.
    row = _run(fmu_path, plant, road="0.15", speed=50)
    assert row["violations"] == 0, _show(row)


def test_wrong_table_is_never_more_than_10_percent_off(wrong_table):
    assert wrong_table["violations"] == 0, _show(wrong_table)


def test_wrong_table_at_2ms_is_never_more_than_10_percent_off(wrong_table_2ms):
    assert wrong_table_2ms["violations"] == 0, _show(wrong_table_2ms)


def test_wrong_table_is_flagged_from_the_first_sample_and_its_rack_mu_never_valid(wrong_table, wrong_table_2ms,
                                                                                 own_table_50):
    # The vehicle record differs: flagged from t = 0 to the end (before the record: within 1 s
    # of small-angle driving, t <= 2.0 s), and not one valid rack-segment sample at 1 and 2 ms,
    # where the same drive with the plant's own table validates the rack path.
    for row in (wrong_table, wrong_table_2ms):
        assert row["mismatch_time"] == 0.0 and row["mismatch_share"] == 1.0, _show(row)
        assert row["valid_by_segment"]["rack"] == 0, _show(row)
    assert own_table_50["valid_by_segment"]["rack"] >= MIN_OWN_RACK_VALID, _show(own_table_50)


def test_mean_torque_valid_share_agrees_with_1ms(mean_torque, one_ms):
    # Measured valid share at 2 / 5 / 10 / 20 ms: ours 29.9 / 28.2 / 28.7 / 25.4 % against
    # 30.3 %; brush 29.7 / 27.9 / 27.9 / 24.2 % against 28.2 %. The brush plant gave 0.0 % at 5
    # and 10 ms while the interval mean was designed for with the sampled torque's bound (its
    # rack σ 0.075), and ours 18.4 % at 20 ms while the held-torque learner read the means'
    # change against the full current-sense noise (no held error learned, the design fell back
    # to the parameters').
    for row in mean_torque:
        assert row["violations"] == 0, _show(row)
        assert abs(row["valid_share"] - one_ms["valid_share"]) * 100 <= rb.AGREE_VALID, (_show(row), _show(one_ms))


def test_mean_torque_steady_error_agrees_with_1ms(mean_torque, one_ms):
    # The published μ over the last 1.5 s, valid or not: within 1 point of the 1 ms run's
    # (measured: ours 0.28 / 0.29 / 0.25 / 0.36 % at 2 / 5 / 10 / 20 ms against 0.30 %; brush
    # 0.51 / 0.60 / 0.56 / 1.46 % against 0.84 %; with the torque sampled at 5 / 10 ms 2.61 /
    # 2.15 % and 7.64 / 6.24 %). Ours at 20 ms read 4.08 % with a one-sample short mean in the
    # μ-change test: a force burst restarted the rack mean.
    for row in mean_torque:
        assert abs(row["steady_err"] - one_ms["steady_err"]) * 100 <= rb.AGREE_STEADY, (row["name"], row["steady_err"],
                                                                                     one_ms["steady_err"])


def test_mean_torque_mu_rise_at_10ms_valid_share_agrees_with_1ms(fmu_path, plant):
    # The μ rise (0.2 → 0.85 at 6 s) changes the force while the rack is still: read as force
    # scatter, it held the brush plant's rack σ high for the rest of the run (0 % valid). The
    # scatter counts only while the car corners steadily. Measured: ours 50.2 % against
    # 52.7 %, brush 27.9 % against 28.2 %.
    one = _run(fmu_path, plant, road="rise")
    row = _run(fmu_path, plant, host_step=10e-3, torque="mean", road="rise")
    assert row["violations"] == 0, _show(row)
    assert abs(row["valid_share"] - one["valid_share"]) * 100 <= rb.AGREE_VALID, (_show(row), _show(one))


def test_mean_torque_at_20ms_on_a_low_road_is_never_more_than_10_percent_off(fmu_path, plant):
    # A 0.1 s rack mean is 5 samples at 20 ms: its σ read half the error, and our plant gave 60
    # valid samples 11 % off here before the mean spanned 20 samples.
    row = _run(fmu_path, plant, host_step=20e-3, torque="mean", road="0.2")
    assert row["violations"] == 0, _show(row)


# The wrong-table runs below take the other plant's table without its vehicle record
# (unchecked): they test the runtime monitor at held host steps, which the record pre-empts.
def test_wrong_table_with_mean_torque_at_2ms_is_never_more_than_10_percent_off(fmu_path, unchecked_tables, plant):
    # Our table on the brush plant reads |z| up to 2.47 here (flagged at 1.73 s); a build where
    # it read 1.93, just short of the flag, confirmed it as fitting, and its rack μ gave 3,044
    # valid samples up to 64 % off.
    row = _run(fmu_path, plant, host_step=2e-3, table=_other(plant), torque="mean", tables=unchecked_tables)
    assert row["violations"] == 0, _show(row)


def test_wrong_table_with_mean_torque_at_5ms_is_flagged_before_the_lead_in_ends(fmu_path, unchecked_tables, plant):
    # The lead-in's small-angle driving runs from 1 to 3 s. Measured: flagged at 1.57 s (ours,
    # the brush table) and 1.76 s (brush, our table); with the interval mean designed for with
    # the sampled torque's bound, 2.02 s and never.
    row = _run(fmu_path, plant, host_step=5e-3, table=_other(plant), torque="mean", tables=unchecked_tables)
    assert row["violations"] == 0, _show(row)
    assert not math.isnan(row["mismatch_time"]) and row["mismatch_time"] <= 3.0, _show(row)


def _flagged_within_1s(row) -> bool:
    # The lead-in's small-angle driving starts at 1 s.
    return not math.isnan(row["mismatch_time"]) and row["mismatch_time"] <= 2.0


def test_wrong_table_with_mean_torque_at_20ms_is_flagged_within_1s_at_30_kmh(fmu_path, unchecked_tables, plant):
    # The lead-in at 0.64°. Measured: flagged at 1.70 s (ours, the brush table) and 1.74 s
    # (brush, our table). While the design took the 20 ticks' mean torque to carry one
    # reading's current-sense noise and its undiscounted long-run force variance for every
    # mean, the brush plant with our table was flagged at 2.18 s.
    row = _run(fmu_path, plant, host_step=20e-3, table=_other(plant), torque="mean", tables=unchecked_tables, speed=30)
    assert row["violations"] == 0, _show(row)
    assert _flagged_within_1s(row), _show(row)


def test_wrong_table_with_mean_torque_at_20ms_is_flagged_within_1s_at_80_kmh(fmu_path, unchecked_tables, plant):
    # The lead-in at 0.09°. Measured: flagged at 1.96 s (ours, the brush table) and 1.64 s
    # (brush, our table). With a 50 ms pre-mean (2.5 samples at 20 ms) the pair's own rate
    # noise, 2σ 217 N/s, passed the turn-in for steady, and ours was flagged at 2.08 s.
    row = _run(fmu_path, plant, host_step=20e-3, table=_other(plant), torque="mean", tables=unchecked_tables, speed=80)
    assert row["violations"] == 0, _show(row)
    assert _flagged_within_1s(row), _show(row)

"""A bounded subset of the robustness campaign (examples/robustness_campaign.py): `valid` keeps
its promise (μ within 10 %) on our plant with the host holding its samples over 1 and 5 ms."""
import pytest

from roadsim import robustness as rb


@pytest.mark.parametrize("host_step", [1e-3, 5e-3])
def test_no_valid_sample_is_more_than_10_percent_off(fmu_path, host_step):
    # 30 km/h, dry road, 2 then 5 m/s²: the second level is the rack path (10.8° of steering).
    row = rb.run(rb.Case("ours", 30, "0.85", "steps", "hil", host_step), fmu_path)
    # The promise of `valid` is exact: not one valid sample more than 10 % off.
    assert row["violations"] == 0, row

"""The AUKF against the plain UKF on the HIL preset (coloured, biased, delayed signals).

The paper's runs hold μ constant, so the plain UKF's process noise is right and the best an
adaptive filter can do is match it. Before the AUKF's divergence test was averaged over the
innovation's colour time and Q̂ kept in the nominal Q's shape (docs/method.md, Filters), the
adaptation turned coloured model error into a larger Q̂ and ρ: S2 HIL μ 0.85 muAukf was off
10.3 % / 4.0 % (small / large angle) against the UKF's 5.2 % / 1.8 %, twice its error.
"""
import pytest

from roadsim import paper
from roadsim.metrics import scenario_metrics


def aukf_error(paper_run, mu, filter_type):
    res = paper_run(paper.Case("S2", mu, "hil", filter_type, "force"))
    m = scenario_metrics(res, paper.segments("S2"), signal="muAukf")
    return m["small"].abs_err + m["large"].abs_err


@pytest.mark.parametrize("mu", paper.MUS)
def test_aukf_is_no_worse_than_plain_ukf_on_hil_noise(paper_run, mu):
    # Measured: AUKF/UKF = 0.99 (μ 0.85) and 1.00 (μ 0.32); at μ 0.85 the paper's form
    # gives 2.03 and each fix alone 1.10 (averaged test) / 1.16 (scaled Q̂). 5 % separates
    # these and leaves room for platform rounding.
    aukf, ukf = aukf_error(paper_run, mu, 1), aukf_error(paper_run, mu, 0)
    assert aukf <= 1.05 * ukf, (aukf, ukf)

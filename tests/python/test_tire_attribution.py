"""The small-angle AUKF reaches the paper's accuracy when the tire curve is its own.

The S1 small-angle test against the Magic-Formula plant is a strict xfail (4.1 % / 5.8 % vs the
paper's 2.9 % / 5.3 %). These runs change only the plant tire's resultant-force curve to the
estimator's normalised Dugoff curve (`roadsim.paper.attribution_cases`); the plant keeps
everything else the estimator does not model (combined-slip form, load-dependent cornering
stiffness, wheel spins, lagged load transfer, drag, sensor noise). Meeting the paper's Table 3
here shows the remaining gap is the tire-model form, not the filter. Measured 0.7 % / 0.2 %.
"""
import pytest

from roadsim import paper
from roadsim.metrics import scenario_metrics

# Table 3 (simulation, S1), small angle: the paper's relative error.
TABLE3_SMALL = {0.85: 0.029, 0.32: 0.053}


@pytest.mark.parametrize("mu", paper.MUS)
def test_small_angle_aukf_meets_table3_on_a_dugoff_curve_plant(paper_run, mu):
    case = paper.Case("S1", mu, "sim", 1, "force", "dugoff")
    res = paper_run(case)
    m = scenario_metrics(res, paper.segments("S1"), signal="muAukf")["small"]
    assert m.rel_err <= TABLE3_SMALL[mu], m

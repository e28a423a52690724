"""Per-segment accuracy metrics of an estimator run.

For a segment [t0, t1) in which the commanded δ is constant:
- steady-state window: the last `window` seconds of the segment (default 2 s);
- absolute error: mean |μ̂ − μ| over the window; relative error: that divided by μ;
- bias: mean(μ̂) − μ over the window (the paper's "estimated value vs set value");
- convergence time to ±10 %: time from t0 until μ̂ enters the ±10 % band and stays in it to t1
  (NaN if it never settles);
- valid share: fraction of the segment's samples with valid = 1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

WINDOW = 2.0
BAND = 0.10


class Run(Protocol):
    """What the metrics read from a run (`driver.Results` is one)."""

    time: np.ndarray
    truth: dict
    outputs: dict


@dataclass
class SegmentMetrics:
    """The metrics of one segment (see the module docstring)."""

    name: str
    t0: float
    t1: float
    mu_true: float
    abs_err: float
    rel_err: float
    bias: float
    t_conv: float
    valid_share: float

    def row(self) -> dict:
        """The fields as a dict (one table row)."""
        return self.__dict__.copy()


def segment_metrics(res: Run, name: str, t0: float, t1: float, signal: str = "mu",
                    window: float = WINDOW, band: float = BAND) -> SegmentMetrics:
    """Metrics of output `signal` against the true μ over the segment [t0, t1)."""
    t = res.time
    seg = (t >= t0) & (t < t1)
    win = seg & (t >= t1 - window)
    est = res.outputs[signal]
    truth = res.truth["mu"]
    mu_true = float(np.mean(truth[win]))
    err = est[win] - truth[win]
    abs_err = float(np.mean(np.abs(err)))
    inside = np.abs(est[seg] - truth[seg]) <= band * np.abs(truth[seg])
    if inside[-1]:
        outside = np.flatnonzero(~inside)
        first_settled = 0 if outside.size == 0 else outside[-1] + 1
        t_conv = float(t[seg][first_settled] - t0)
    else:
        t_conv = math.nan
    return SegmentMetrics(
        name=name, t0=t0, t1=t1, mu_true=mu_true, abs_err=abs_err, rel_err=abs_err / mu_true,
        bias=float(np.mean(err)), t_conv=t_conv,
        valid_share=float(np.mean(res.outputs["valid"][seg] > 0.5)),
    )


def scenario_metrics(res: Run, segments: list[tuple[str, float, float]], signal: str = "mu",
                     window: float = WINDOW) -> dict:
    """{segment name: SegmentMetrics} for [(name, t0, t1), ...]."""
    return {n: segment_metrics(res, n, a, b, signal, window) for n, a, b in segments}


def valid_violations(res: Run, tolerance: float = 0.10) -> dict:
    """Where `valid` is true, how often and how far the fused μ leaves ±tolerance of the truth."""
    valid = res.outputs["valid"] > 0.5
    rel = np.abs(res.outputs["mu"] - res.truth["mu"]) / res.truth["mu"]
    bad = valid & (rel > tolerance)
    return dict(
        valid_samples=int(valid.sum()), violations=int(bad.sum()),
        worst=float(rel[valid].max()) if valid.any() else 0.0,
        first_violation_time=float(res.time[bad][0]) if bad.any() else math.nan,
    )

"""Self-checks on every calibration record: is the vehicle in quasi-steady cornering, and is the
estimator's rackForce a live measurement of it?

Each check returns a boolean array (True = this sample is bad); `first_violation` gives the
earliest bad sample and its reason. The thresholds are wide of a quasi-static sweep on either
test plant (docs/calibration.md gives the margins measured on both) and narrow of a spin.
"""
from __future__ import annotations

import numpy as np

# |β| beyond 0.25 rad (14°): the kinematic sideslip of a 15° lock at walking pace is 0.15 rad.
BETA_LIMIT = 0.25
# |dβ/dt| beyond 0.15 rad/s, over SMOOTH_RATE: a 2°/s sweep turns β by < 0.03 rad/s.
BETA_RATE_LIMIT = 0.15
SMOOTH_RATE = 0.05
# v_x off the set speed by more than 3 % (or 0.1 m/s near standstill).
SPEED_DROP = 0.03
SPEED_FLOOR = 0.1
# a_y − v_x·r is v̇_y: quasi-static below 1 m/s² + 10 % of |a_y| (a spin gives several m/s²;
# a sweep near the tire peak turns β by up to 0.02 rad/s, 0.7 m/s² at 120 km/h).
AY_SLACK = 1.0
AY_REL = 0.10
# At the end of the held top, β still drifting by more than 0.001 rad over the last second: the
# top is past the stable range (a slowly diverging equilibrium at the friction limit drifts
# 0.002 rad/s and spins when held longer; a settled top drifts < 1e-4 on both test plants).
HOLD_DRIFT = 0.001
HOLD_WINDOW = 1.0
# δ off its command by more than 0.2° (0.0035 rad): the actuator is saturated or lagging.
DELTA_ERROR = 0.2 * np.pi / 180.0
# rackForce bit-identical for FROZEN samples in a row while δ moves: the FMU holds its output.
FROZEN = 20
# The estimator's plausibility limits on its inputs (src/estimator/validity.rs `inputs_are_sane`):
# beyond them it treats the inputs as garbage and holds its outputs.
INPUT_LIMITS = {
    "frontWheelAngle": 1.0, "vehicleSpeed": 100.0, "longitudinalAcceleration": 50.0,
    "lateralAcceleration": 50.0, "yawRate": 10.0, "sideslipAngle": 1.0,
    "wheelSpeedFL": 1000.0, "wheelSpeedFR": 1000.0, "wheelSpeedRL": 1000.0, "wheelSpeedRR": 1000.0,
    "motorAngle": 1.0e4, "rackPosition": 1.0, "motorTorque": 1.0e3,
}


def _rate(x, step, window):
    n = max(int(round(window / step)), 1)
    d = np.zeros_like(x)
    d[n:] = (x[n:] - x[:-n]) / (n * step)
    return d


def _frozen(force, delta):
    same = np.zeros(len(force), dtype=bool)
    same[1:] = (force[1:] == force[:-1]) & (delta[1:] != delta[:-1])
    run = np.zeros(len(force), dtype=int)
    for i in np.flatnonzero(same):  # only the (rare) repeated samples
        run[i] = run[i - 1] + 1
    return run >= FROZEN


def violations(inputs: dict, delta_cmd: np.ndarray, force: np.ndarray, speed: float,
               step: float, hold_end: float | None = None) -> dict:
    """Reason -> boolean array over the record's samples. `hold_end`: time at which a held δ
    ends, where the state must have settled."""
    beta = inputs["sideslipAngle"]
    vx = inputs["vehicleSpeed"]
    ay = inputs["lateralAcceleration"]
    r = inputs["yawRate"]
    delta = inputs["frontWheelAngle"]
    out = {
        "|beta| above limit": np.abs(beta) > BETA_LIMIT,
        "|dbeta/dt| above limit": np.abs(_rate(beta, step, SMOOTH_RATE)) > BETA_RATE_LIMIT,
        "v_x off the set speed": np.abs(vx - speed) > max(SPEED_DROP * speed, SPEED_FLOOR),
        "a_y inconsistent with v_x*r": np.abs(ay - vx * r) > AY_SLACK + AY_REL * np.abs(ay),
        "delta not tracking its command": np.abs(delta - delta_cmd) > DELTA_ERROR,
        "rackForce not finite": ~np.isfinite(force),
        "rackForce frozen": _frozen(force, delta),
    }
    insane = np.zeros(len(force), dtype=bool)
    for name, limit in INPUT_LIMITS.items():
        insane |= ~(np.abs(inputs[name]) <= limit)
    out["estimator inputs implausible (held output)"] = insane
    unsettled = np.zeros(len(force), dtype=bool)
    k = int(round(hold_end / step)) if hold_end is not None else -1
    j = k - int(round(HOLD_WINDOW / step))
    if 0 <= j and k < len(beta) and abs(beta[k] - beta[j]) > HOLD_DRIFT:
        unsettled[k] = True
    out["not settled at the held top"] = unsettled
    return out


def severity(inputs: dict, delta_cmd: np.ndarray, speed: float, step: float) -> np.ndarray:
    """Per sample, the largest of the continuous checks as a fraction of its limit (≥ 1: bad)."""
    beta = inputs["sideslipAngle"]
    vx, ay, r = inputs["vehicleSpeed"], inputs["lateralAcceleration"], inputs["yawRate"]
    parts = (
        np.abs(beta) / BETA_LIMIT,
        np.abs(_rate(beta, step, SMOOTH_RATE)) / BETA_RATE_LIMIT,
        np.abs(vx - speed) / max(SPEED_DROP * speed, SPEED_FLOOR),
        np.abs(ay - vx * r) / (AY_SLACK + AY_REL * np.abs(ay)),
        np.abs(inputs["frontWheelAngle"] - delta_cmd) / DELTA_ERROR,
    )
    return np.nan_to_num(np.maximum.reduce(parts), nan=np.inf)


def onset(sev: np.ndarray, k: int, level: float = 0.5) -> int:
    """The last sample before k at which every continuous check was below `level` of its limit:
    where the trouble found at k began (a slow divergence crosses its limit late)."""
    calm = np.flatnonzero(sev[:k] < level)
    return int(calm[-1]) if calm.size else 0


class Watch:
    """The continuous checks sample by sample, so a failing sweep stops early (`violations` on the
    whole record stays the authority)."""

    def __init__(self, speed: float, step: float, start: int):
        self.speed, self.start, self.k = speed, start, 0
        self.lag = max(int(round(SMOOTH_RATE / step)), 1)
        self.rate_scale = 1.0 / (self.lag * step)
        self.beta = []
        self.drop = max(SPEED_DROP * speed, SPEED_FLOOR)

    def bad(self, row, delta_cmd: float, force: float) -> bool:
        """row: the 13 inputs in SIGNALS order."""
        beta = row[5]
        self.beta.append(beta)
        k, self.k = self.k, self.k + 1
        if k < self.start:
            return False
        rate = (beta - self.beta[k - self.lag]) * self.rate_scale if k >= self.lag else 0.0
        vx, ay, r = row[1], row[3], row[4]
        return not (abs(beta) <= BETA_LIMIT and abs(rate) <= BETA_RATE_LIMIT
                    and abs(vx - self.speed) <= self.drop
                    and abs(ay - vx * r) <= AY_SLACK + AY_REL * abs(ay)
                    and abs(row[0] - delta_cmd) <= DELTA_ERROR and abs(force) < float("inf"))


def first_violation(bad: dict):
    """(index, reason) of the earliest bad sample, or None."""
    best = None
    for reason, mask in bad.items():
        idx = np.flatnonzero(mask)
        if idx.size and (best is None or idx[0] < best[0]):
            best = (int(idx[0]), reason)
    return best


def margins(inputs: dict, delta_cmd: np.ndarray, speed: float, step: float) -> dict:
    """How close a record came to each limit (the largest value over the record)."""
    vx, ay, r = inputs["vehicleSpeed"], inputs["lateralAcceleration"], inputs["yawRate"]
    return {
        "beta_max": float(np.max(np.abs(inputs["sideslipAngle"]))),
        "beta_rate_max": float(np.max(np.abs(_rate(inputs["sideslipAngle"], step, SMOOTH_RATE)))),
        "speed_error_max": float(np.max(np.abs(vx - speed))),
        "ay_residual_max": float(np.max(np.abs(ay - vx * r) - AY_REL * np.abs(ay))),
        "delta_error_max": float(np.max(np.abs(inputs["frontWheelAngle"] - delta_cmd))),
    }


def hold_drift(inputs: dict, step: float, hold_end: float) -> float:
    beta = inputs["sideslipAngle"]
    k = int(round(hold_end / step))
    j = k - int(round(HOLD_WINDOW / step))
    return float(abs(beta[k] - beta[j])) if 0 <= j and k < len(beta) else float("nan")

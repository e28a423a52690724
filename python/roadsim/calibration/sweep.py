"""One (speed, μ) curve: slow up-and-down δ sweep, self-checked, truncated at the last good angle.

The plant drives at constant speed while δ is swept slowly from 0 to δ_max(v) and back; the
estimator FMU's `rackForce` (the ESO estimate, as in the paper) is recorded against the
measured δ, each branch smoothed and resampled onto the shared angle grid, and the two
branches averaged (the vehicle's and the observer's lags shift them in opposite directions and
cancel to first order).

- δ_max(v) = min(15°, 2 g L / v²): the linear-bicycle angle for 2 g, where every front tire is
  deep in saturation. Beyond it there is no data: the table stores null there.
- The fast part of the sweep takes SWEEP_TIME whatever the speed, so it is equally
  quasi-static in lateral acceleration; around the tire peak (BAND) it is SLOW times slower.
- Every record is self-checked (`checks`), the held top included. On the first bad sample the
  sweep is re-run to the angle reached LOOKBACK before the last calm sample, up to ATTEMPTS
  times. If none of them passes, the lowest failing top is halved until a sweep passes (not
  below MIN_ANGLE), then bisected BISECT times between the highest passing and the lowest
  failing top. The curve is stored up to the highest passing sweep's top and null beyond it;
  at most MAX_SWEEPS sweeps per curve.
- At 0 km/h the car stands still: the rack force is the μ-independent weight-jacking moment
  plus rack damping, the curves coincide and the table says so.
- The estimator runs with a minimal bootstrap table (rackTableFile): the ESO's rackForce does
  not depend on the table, and a shipped table must not feed into its own calibration.
"""
from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..scenario import DEG, Scenario, constant
from ..sensors import SIGNALS
from . import checks
from .fmi import Slave
from .protocol import PlantSpec, check_sensors, plant_facts

GRAVITY = 9.81  # the sweep schedule's g (a choice of angle range, not a plant property)
ANGLE_MAX = 15.0 * DEG
ANGLES = np.round(np.arange(0.0, 15.0 + 1e-9, 0.05) * DEG, 8)
SWEEP_START = 0.5
SWEEP_TIME = 16.0  # up and down together at the fast rate
# Near the front axle's force peak the lateral dynamics slow down (the peak is a saddle of the
# steady-state curve): at μ 0.32, 50 km/h the branches there still differ by 90 N at 2°/s and
# their mean misses the held state by 33 N at 3.89°. The sweep is SLOW times slower where the
# linear-bicycle lateral acceleration v²δ/L lies in BAND·μg (peak ≈ 1.1 μg, ringing past it).
BAND = (0.5, 2.5)
SLOW = 3.0
# The top is held HOLD s: a stability test. Past the limit a slow sweep can cross an unstable
# equilibrium and come back before the divergence shows (the brush plant at 50 km/h, μ 0.4
# passed 4.8° in a sweep, yet spins within 3 s of a held 4.15°); held, it shows.
HOLD = 3.0
SETTLE = 0.2
OVERSHOOT = 0.05
STEP = 1e-3
# Speed-loop bandwidth [1/s] asked of the plant (`hold_speed`). A soft road loop (1/s) lets v_x
# drift by up to 0.25 m/s during the sweep, differently on the two branches: +16 N on the mean
# at 2.78°, 50 km/h, μ 0.85. A stiff loop holds v_x like a dynamometer; the steady state it
# converges to is the same (v_x = set speed).
SPEED_BANDWIDTH = 20.0
# Centred moving average before resampling [s]: the first plant's SbW position loop chatters at
# 200 Hz on a ramp and the ESO output carries it (±19 N); one sample per grid angle would alias
# that into a ripple over δ that the branch average does not cancel. 0.1 s = 20 periods.
SMOOTH = 0.1
DIGITS = 3  # force rounding in the JSON [N]: 1 mN, far below rackForceResolution (40 N)
# A violation is detected after the onset of instability: re-sweep to the angle reached
# LOOKBACK before the last sample at which every check was below half its limit; give up
# (no data) after ATTEMPTS sweeps or below MIN_ANGLE.
LOOKBACK = 0.2
ATTEMPTS = 4
MIN_ANGLE = 0.5 * DEG
# The shrink steps cut ≥ 10 % a sweep, so the fourth sweep's top is 0.73 of the first at most;
# the oversteering brush car on μ 0.2/0.4 is stable only far below δ_max(v) from 30 km/h. Then
# the lowest failing top is halved (HALVINGS take ANGLE_MAX to MIN_ANGLE: 15° / 2⁵ < 0.5°) and
# BISECT bisections of [pass, fail] leave the stored top within 1/16 of the lowest failing top
# after a halving (6 %, finer than the 10 % shrink step).
HALVINGS = int(np.ceil(np.log2(ANGLE_MAX / MIN_ANGLE)))
BISECT = 3
MAX_SWEEPS = ATTEMPTS + HALVINGS + BISECT  # 12: the CPU of one curve is bounded
# Stop recording this long after the first bad sample: the rest cannot be used.
ABORT_AFTER = 0.2

_BOOTSTRAP = {
    "format": "road-adhesion-rack-table", "version": 2,
    "description": "calibration bootstrap: the ESO rackForce output does not depend on this table",
    "plant": "none", "mu": [0.2, 1.0], "speeds": [0.0], "angles": [0.0, 0.2],
    "maxAngle": [[0.2, 0.2]], "force": [[[0.0, 100.0], [0.0, 500.0]]],
}
_BOOT_PATH: dict = {}


def bootstrap_table() -> str:
    """Path of this process's bootstrap table (written once, in its own temporary directory)."""
    path = _BOOT_PATH.get(os.getpid())
    if path is None or not os.path.isfile(path):
        path = os.path.join(tempfile.mkdtemp(prefix="roadsim-cal-"), "bootstrap_rack_table.json")
        with open(path, "w") as fh:
            json.dump(_BOOTSTRAP, fh)
        _BOOT_PATH[os.getpid()] = path
    return path


def sweep_limit(speed: float, wheelbase: float) -> float:
    if speed <= 0.0:
        return ANGLE_MAX
    return min(ANGLE_MAX, 2.0 * GRAVITY * wheelbase / speed**2)


class Sweep:
    """δ(t): d_lo until t0, up to d_hi, hold `hold`, back to d_lo (mirror image), then d_lo.

    The rate is `rate` except inside `band` (an angle interval), where it is rate / SLOW."""

    def __init__(self, t0: float, d_lo: float, d_hi: float, rate: float, band, hold: float):
        a, b = (min(max(x, d_lo), d_hi) for x in band)
        knots = np.array([d_lo, a, b, d_hi])
        dt = np.diff(knots) / rate * np.array([1.0, SLOW, 1.0])
        up = t0 + np.concatenate(([0.0], np.cumsum(dt)))
        self.t_top = float(up[-1])
        self.t_end = float(2.0 * up[-1] + hold - t0)
        # The way down mirrors the way up about the middle of the hold.
        self.t = np.concatenate((up, 2.0 * up[-1] + hold - up[::-1])).tolist()
        self.d = np.concatenate((knots, knots[::-1])).tolist()
        self._k = 0

    def __call__(self, t: float) -> float:
        # Piecewise linear, scalar: the driver asks once per step with increasing t.
        ts, ds = self.t, self.d
        if t <= ts[0]:
            return ds[0]
        if t >= ts[-1]:
            return ds[-1]
        k = self._k if ts[self._k] <= t else 0
        while ts[k + 1] <= t:
            k += 1
        self._k = k
        span = ts[k + 1] - ts[k]
        return ds[k] if span <= 0.0 else ds[k] + (ds[k + 1] - ds[k]) * (t - ts[k]) / span


def profile(speed: float, mu: float, d_max: float, wheelbase: float) -> Sweep:
    # Start and end a little below 0 and turn a little above d_max, so every grid angle up to
    # d_max lies inside both branches (not at a turnaround, where the lags do not cancel).
    lo, hi = -OVERSHOOT * d_max, (1 + OVERSHOOT) * d_max
    if speed > 0.0:
        band = [k * mu * GRAVITY * wheelbase / speed**2 for k in BAND]
    else:
        band = [hi, hi]
    return Sweep(SWEEP_START, lo, hi, (hi - lo) / (SWEEP_TIME / 2.0), band, HOLD)


class _Estimator:
    """The estimator FMU: the 13 inputs in, rackForce out, once per step."""

    def __init__(self, fmu_path: str, parameters: dict):
        self.fmu = Slave(fmu_path, parameters, "calibration")
        self.inputs = self.fmu.channel(SIGNALS)
        self.output = self.fmu.channel(["rackForce"])

    def step(self, t: float, dt: float, row) -> float:
        self.fmu.put(self.inputs, row, t)
        self.fmu.step(t, dt)
        return self.fmu.take(self.output, t)[0]

    def close(self):
        self.fmu.close()


def record_run(plant, fmu_path: str, est_params: dict, sc: Scenario, name: str,
               watch: bool = True) -> dict:
    """Run `sc`; arrays of the 13 inputs, the δ command and rackForce per sample. With `watch`,
    stop ABORT_AFTER after the first sample that fails a continuous check."""
    n = int(round(sc.duration / STEP))
    est = _Estimator(fmu_path, {"rackTableFile": bootstrap_table(), **est_params})
    inputs = np.empty((n, len(SIGNALS)))
    force = np.empty(n)
    dcmd = np.empty(n)
    guard = checks.Watch(sc.speed, STEP, int(round(SWEEP_START / STEP))) if watch else None
    stop = n
    try:
        plant.reset(sc, STEP)
        for k in range(n):
            t = k * STEP
            m = plant.sensors()
            if k == 0:
                check_sensors(m, name)
            row = [m[s] for s in SIGNALS]
            inputs[k] = row
            dcmd[k] = sc.delta(t)
            force[k] = est.step(t, STEP, row)
            if guard is not None and stop == n and guard.bad(row, dcmd[k], force[k]):
                stop = min(n, k + int(round(ABORT_AFTER / STEP)))
            if k + 1 >= stop:
                n = k + 1
                break
            plant.step(STEP)
    finally:
        est.close()
    return {"inputs": {s: inputs[:n, i] for i, s in enumerate(SIGNALS)},
            "delta_cmd": dcmd[:n], "force": force[:n], "time": np.arange(n) * STEP}


def record(plant, fmu_path: str, est_params: dict, speed: float, mu: float, prof: Sweep,
           name: str) -> dict:
    """One sweep (`record_run` of the profile at constant speed and μ)."""
    sc = Scenario(name=f"cal-{speed:.3f}-{mu}", duration=prof.t_end + SETTLE, speed=speed,
                  delta=prof, mu=constant(mu), preset="none")
    return record_run(plant, fmu_path, est_params, sc, name)


def _smooth(x, n):
    return np.convolve(x, np.full(n, 1.0 / n), mode="valid")


def _branch(delta, force, grid):
    order = np.argsort(delta, kind="stable")
    return np.interp(grid, delta[order], force[order])


def curve_from(rec: dict, prof: Sweep, d_max: float) -> list:
    """Branch-averaged force on ANGLES up to d_max; None beyond (no data there)."""
    t = rec["time"]
    delta, force = rec["inputs"]["frontWheelAngle"], rec["force"]
    up = (t >= SWEEP_START) & (t < prof.t_top)
    down = (t >= prof.t_top + HOLD) & (t < prof.t_end)
    n = int(round(SMOOTH / STEP))
    curve = 0.5 * sum(_branch(_smooth(delta[b], n), _smooth(force[b], n), ANGLES) for b in (up, down))
    curve = np.round(curve, DIGITS)
    return [float(f) if a <= d_max + 1e-12 else None for a, f in zip(ANGLES, curve)]


@dataclass
class Curve:
    """One calibrated curve and how it was obtained."""

    speed: float
    mu: float
    force: list  # on ANGLES; None beyond max_angle
    max_angle: float | None  # [rad] the curve holds data for |δ| ≤ max_angle; None: no data
    sweep_limit: float  # [rad] δ_max(v) asked for
    # One dict per sweep but the stored one: failed, or passed below a higher passing top.
    truncations: list = field(default_factory=list)
    margins: dict = field(default_factory=dict)  # closest approach to each limit, last sweep
    cpu: float = 0.0
    plant: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


def calibrate_curve(spec: PlantSpec, fmu_path: str, speed: float, mu: float,
                    wheelbase: float | None = None, est_params: dict | None = None,
                    angle_max: float | None = None) -> Curve:
    """The self-checked curve of one (speed, μ), built in this process from `spec`.
    `angle_max` replaces δ_max(v) as the first sweep's top (a diagnostic: sweep past the limit)."""
    cpu0 = time.process_time()
    plant = spec.build()
    facts = plant_facts(plant, spec, wheelbase)
    if facts.speed_hold:
        plant.hold_speed(SPEED_BANDWIDTH)
    params = facts.fmu_parameters(est_params)
    limit = d_max = sweep_limit(speed, facts.wheelbase) if angle_max is None else angle_max
    truncations = []

    def attempt(top: float, step: str):
        """A sweep to `top`; its entry is appended to `truncations`. The record and profile if
        it passed every check, else None."""
        prof = profile(speed, mu, top, facts.wheelbase)
        rec = record(plant, fmu_path, params, speed, mu, prof, facts.name)
        active = rec["time"] >= SWEEP_START
        bad = checks.violations(rec["inputs"], rec["delta_cmd"], rec["force"], speed, STEP,
                                hold_end=prof.t_top + HOLD)
        hit = checks.first_violation({k: v & active for k, v in bad.items()})
        if hit is None and len(rec["time"]) >= int(round((prof.t_end + SETTLE) / STEP)):
            truncations.append({"reason": "passed; a higher top passed too", "time": None,
                                "delta": None, "sweep_top": float(top),
                                "last_good_angle": float(top), "step": step})
            return rec, prof
        k, reason = hit if hit is not None else (len(rec["time"]) - 1, "record ended early")
        t_bad = float(rec["time"][k])
        sev = checks.severity(rec["inputs"], rec["delta_cmd"], speed, STEP)
        t_calm = float(rec["time"][checks.onset(sev, k)]) - LOOKBACK
        good = abs(prof(t_calm)) if t_calm > SWEEP_START else 0.0
        truncations.append({"reason": reason, "time": t_bad,
                            "delta": float(rec["inputs"]["frontWheelAngle"][k]),
                            "sweep_top": float(top), "last_good_angle": good, "step": step})
        return None

    best = None  # (top, record, profile) of the highest passing sweep
    fail = d_max  # the lowest failing top
    for _ in range(ATTEMPTS):
        out = attempt(d_max, "shrink")
        if out is not None:
            best = (d_max, *out)
            break
        fail = d_max
        # Strictly lower each time: a violation after the turnaround points below the top.
        d_max = min(truncations[-1]["last_good_angle"] / (1.0 + OVERSHOOT), 0.9 * d_max)
        if d_max < MIN_ANGLE:
            break
    if best is None:
        # The shrink steps did not reach the stable range: halve, then bisect.
        for _ in range(HALVINGS):
            if fail <= MIN_ANGLE:
                break
            top = max(0.5 * fail, MIN_ANGLE)
            out = attempt(top, "halve")
            if out is not None:
                best = (top, *out)
                break
            fail = top
        for _ in range(BISECT if best is not None else 0):
            top = 0.5 * (best[0] + fail)
            out = attempt(top, "bisect")
            if out is not None:
                best = (top, *out)
            else:
                fail = top
    close_plant(plant)
    if best is None:
        return Curve(speed, mu, [None] * len(ANGLES), None, limit, truncations, {},
                     time.process_time() - cpu0, facts.name)
    top, rec, prof = best
    # Every sweep but the stored one stays listed (superseded passes too): the report counts them.
    stored = max(i for i, t in enumerate(truncations) if t["sweep_top"] == top and t["time"] is None)
    del truncations[stored]
    active = rec["time"] >= SWEEP_START
    live = {k: v[active] for k, v in rec["inputs"].items()}
    margins = checks.margins(live, rec["delta_cmd"][active], speed, STEP)
    margins["hold_drift"] = checks.hold_drift(rec["inputs"], STEP, prof.t_top + HOLD)
    return Curve(speed, mu, curve_from(rec, prof, top), top, limit, truncations, margins,
                 time.process_time() - cpu0, facts.name)


def close_plant(plant):
    close = getattr(plant, "close", None)  # FMU plants free their instance
    if callable(close):
        close()

"""Peer comparison: our plain UKF (Rust, filterType 0) against the same 4-state friction UKF
written with filterpy (pinned in requirements.txt), on identical inputs.

    .venv/bin/python examples/peer_ukf_filterpy.py [--duration 13] [--repeats 5]

1. Inputs: the roadsim plant (force mode, `sim` sensor noise) drives the paper's S1 manoeuvre
   (50 km/h, μ = 0.85, δ = 0 → 2.22° → 11.11°); the sensor rows are written to a CSV.
2. Rust: `cargo run --release --example ukf_trajectory` runs the estimator's own MuFilter on
   them and writes its settings (Q, R, P0, x0, α/β/κ, bounds, vehicle parameters) and the μ
   trajectory.
3. filterpy: `UnscentedKalmanFilter` + `MerweScaledSigmaPoints` with those settings, the
   measurement model re-implemented here in Python from the method notes (loads, slip angles
   and ratios, Dugoff F0 at μ = 1, H of the force/moment sums, the slip spread), on the same
   inputs.
4. Prints the largest μ difference (must be ≤ 1e-6), the largest relative H difference, and
   the speed ratio filterpy / Rust of one predict + update (medians over the repeats).

What makes it apples to apples (each is what our UKF does, added to filterpy around its
predict/update, not a change to filterpy):
- the model is the estimator's (`Estimator::step_aukf`): H at the low-passed operating point,
  R = nominal + (spread of H over λ ± slipRatioNoise)·diag(μ) squared, set before each step,
  and a process of a common random walk plus a wheel split that decays by `decay` per sample;
- the update's sigma points are redrawn from P_{k|k-1}: filterpy 2.0's predict() already
  does this (`sigmas_f = sigma_points(x, P)` after the transform), as ours does;
- after each update our filter clamps μ to [muMin, muMax] and projects P onto eigenvalues in
  [0, p_max] (`clamp_and_project`); filterpy has neither, so they are applied after update();
- no excitation gate: the Rust example, too, runs predict + update on every sample.

Model version: the measurement model (both sides) is the estimator's as of commit 424a83c;
the core has since refined how H and R account for the slip-ratio error (4fef0a3). The UKF
itself, which is what this compares, is the same.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))

# Tolerance of the cross-check: both filters do the same arithmetic in a different order
# (numpy's inv vs our Cholesky solve, LAPACK's vs our eigen-decomposition), so they may differ
# by rounding, amplified at most mildly by a contracting filter: 1e-6 is the bound and
# five orders above the ~1e-11 this reaches.
MU_TOLERANCE = 1.0e-6

SIGNALS = (
    "frontWheelAngle", "vehicleSpeed", "longitudinalAcceleration", "lateralAcceleration",
    "yawRate", "sideslipAngle", "wheelSpeedFL", "wheelSpeedFR", "wheelSpeedRL", "wheelSpeedRR",
    "motorAngle", "rackPosition", "motorTorque",
)
MAX_SLIP_RATIO = 0.95  # src/estimator/tire.rs
F64_MIN_POSITIVE = sys.float_info.min


# --- inputs -----------------------------------------------------------------------------

def plant_inputs(duration: float, mu: float = 0.85, dt: float = 1e-3) -> list[dict]:
    """Sensor rows of the roadsim plant on the paper's S1 manoeuvre (force mode, `sim` noise)."""
    from roadsim import paper
    from roadsim.plant import VehiclePlant

    case = paper.Case("S1", mu, "sim", 0, "force")
    scenario = paper.scenario(case)
    plant = VehiclePlant(mode="force")
    plant.reset(scenario, dt)
    rows = []
    for _ in range(int(round(duration / dt))):
        rows.append(plant.sensors())
        plant.step(dt)
    return rows


def write_inputs(rows: list[dict], path: str) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(SIGNALS)
        for r in rows:
            w.writerow([repr(float(r[k])) for k in SIGNALS])  # repr round-trips exactly


# --- Rust side --------------------------------------------------------------------------

def run_rust(inputs_csv: str, prefix: str, repeats: int) -> tuple[dict, np.ndarray, float]:
    """(settings, per-sample table [H(12), y(3), μ(4)], seconds per predict+update)."""
    cmd = ["cargo", "run", "--quiet", "--release", "--example", "ukf_trajectory", "--",
           inputs_csv, prefix, str(repeats)]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    seconds = float(out.split()[1])
    with open(prefix + ".json") as fh:
        settings = json.load(fh)
    table = np.loadtxt(prefix + ".csv", delimiter=",", skiprows=1, ndmin=2)
    return settings, table, seconds


# --- measurement model, re-implemented from the method notes (§2–3) ----------------------

class MeasurementModel:
    """H(δ, F0) with y = [a_x, a_y, ṙ] = H μ, evaluated at the low-passed operating point
    (a_x, a_y, r, v_x, wheel speeds) as the estimator does, the secant spread of H over
    λ ± slipRatioNoise (which enters R), and ṙ from the backward-Euler filtered derivative."""

    OP_SIGNALS = ("longitudinalAcceleration", "lateralAcceleration", "yawRate", "vehicleSpeed",
                  "wheelSpeedFL", "wheelSpeedFR", "wheelSpeedRL", "wheelSpeedRR")

    def __init__(self, v: dict, dt: float):
        self.v, self.dt = v, dt
        half = 0.5 * v["track"]
        self.pos = ((v["a"], half), (v["a"], -half), (-v["b"], half), (-v["b"], -half))
        self.op = None
        self.last_rate = None
        self.yaw_acc = 0.0

    def _loads(self, ax, ay):
        v = self.v
        wb, m, h = v["a"] + v["b"], v["mass"], v["h_cg"]
        front = m * (v["gravity"] * v["b"] - ax * h) / wb
        rear = m * (v["gravity"] * v["a"] + ax * h) / wb
        lat_f = m * ay * h * v["b"] / (v["track"] * wb)
        lat_r = m * ay * h * v["a"] / (v["track"] * wb)
        return [max(f, 0.0) for f in (0.5 * front - lat_f, 0.5 * front + lat_f, 0.5 * rear - lat_r, 0.5 * rear + lat_r)]

    @staticmethod
    def _dugoff_mu1(fz, cx, cy, lam, alpha):
        lam = min(max(lam, -MAX_SLIP_RATIO), MAX_SLIP_RATIO)
        fz = max(fz, 0.0)
        tan_a = math.tan(alpha)
        one_minus = 1.0 - lam
        demand = math.sqrt(cx * cx * lam * lam + cy * cy * tan_a * tan_a)
        if demand <= F64_MIN_POSITIVE:
            return 0.0, 0.0
        big_l = fz * one_minus / (2.0 * demand)
        f = big_l * (2.0 - big_l) if big_l < 1.0 else 1.0
        return cx * lam / one_minus * f, cy * tan_a / one_minus * f

    def _column(self, i, steer, fx, fy):
        x, y = self.pos[i]
        s, c = math.sin(steer), math.cos(steer)
        big_x, big_y = fx * c - fy * s, fx * s + fy * c
        v = self.v
        return (big_x / v["mass"], big_y / v["mass"], (x * big_y - y * big_x) / v["i_z"])

    def step(self, u: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(H, spread of H over λ ± σ, y) for one sample."""
        v, dt = self.v, self.dt
        raw = [u[k] for k in self.OP_SIGNALS]
        if self.op is None:
            self.op = raw
        else:
            tau = v["load_tau"]
            self.op = [(tau * s + dt * x) / (tau + dt) for s, x in zip(self.op, raw)]
        r_meas = u["yawRate"]
        if self.last_rate is None:
            self.yaw_acc = 0.0
        else:
            tau = v["yaw_acc_tau"]
            self.yaw_acc = (tau * self.yaw_acc + (r_meas - self.last_rate)) / (tau + dt)
        self.last_rate = r_meas
        y_meas = np.array([u["longitudinalAcceleration"], u["lateralAcceleration"], self.yaw_acc])
        h, spread = np.zeros((3, 4)), np.zeros((3, 4))
        ax, ay, r, vx = self.op[:4]
        wheel = self.op[4:]
        if not (u["vehicleSpeed"] >= v["v_min"] and vx > 0.0):
            return h, spread, y_meas
        d = u["frontWheelAngle"]
        vy = vx * math.tan(u["sideslipAngle"])
        loads = self._loads(ax, ay)
        sigma = v["slip_noise"]
        for i, (x, y) in enumerate(self.pos):
            steer = d if i < 2 else 0.0
            wvx, wvy = vx - r * y, vy + r * x
            alpha = steer - math.atan(wvy / wvx) if wvx > 0.0 else 0.0
            v_w = wvx * math.cos(steer) + wvy * math.sin(steer)
            v_r = wheel[i] * v["wheel_radius"]
            scale = max(v_r, v_w)
            lam = min(max((v_r - v_w) / scale, -MAX_SLIP_RATIO), MAX_SLIP_RATIO) if scale > 1e-3 else 0.0
            h[:, i] = self._column(i, steer, *self._dugoff_mu1(loads[i], v["c_x"], v["c_y"], lam, alpha))
            hi = self._dugoff_mu1(loads[i], v["c_x"], v["c_y"], lam + sigma, alpha)
            lo = self._dugoff_mu1(loads[i], v["c_x"], v["c_y"], lam - sigma, alpha)
            spread[:, i] = self._column(i, steer, 0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]))
        return h, spread, y_meas


# --- filterpy side ----------------------------------------------------------------------

def matrix(settings: dict, key: str, n: int) -> np.ndarray:
    """nalgebra stores column-major."""
    return np.array(settings[key], dtype=float).reshape(n, n, order="F")


def make_filterpy(settings: dict):
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    decay = settings["decay"]

    def fx(x, dt):
        mean = x.mean()
        return mean + (x - mean) * decay

    points = MerweScaledSigmaPoints(4, alpha=settings["alpha"], beta=settings["beta"], kappa=settings["kappa"])
    ukf = UnscentedKalmanFilter(dim_x=4, dim_z=3, dt=settings["dt"], hx=None, fx=fx, points=points)
    ukf.x = np.array(settings["x0"], dtype=float)
    ukf.P = matrix(settings, "P0", 4)
    ukf.Q = matrix(settings, "Q", 4)
    ukf.R = matrix(settings, "R", 3)
    return ukf


def clamp_and_project(ukf, settings: dict) -> None:
    """What our update does after the Kalman step: μ into [muMin, muMax] (a non-finite μ to the
    middle), P symmetrized with its eigenvalues clipped to [0, p_max]."""
    lo, hi = settings["x_min"], settings["x_max"]
    x = np.where(np.isfinite(ukf.x), np.clip(ukf.x, lo, hi), 0.5 * (lo + hi))
    sym = 0.5 * (ukf.P + ukf.P.T)
    w, vecs = np.linalg.eigh(sym)
    if w.min() <= 0.0 or w.max() >= settings["p_max"]:
        sym = vecs @ np.diag(np.clip(w, 0.0, settings["p_max"])) @ vecs.T
        sym = 0.5 * (sym + sym.T)
    ukf.x, ukf.P = x, sym


def run_filterpy(settings: dict, samples: list) -> tuple[np.ndarray, float]:
    """μ after every update, and the seconds of one step: R from the slip spread at the
    current μ's, predict, update, clamp/projection."""
    ukf = make_filterpy(settings)
    r_nominal = ukf.R.copy()
    mu = np.empty((len(samples), 4))
    t0 = time.perf_counter()
    for k, (h, spread, y) in enumerate(samples):
        g = spread * ukf.x  # spread · diag(μ)
        ukf.R = r_nominal + g @ g.T
        ukf.predict()
        ukf.update(y, hx=lambda x, h=h: h @ x)
        clamp_and_project(ukf, settings)
        mu[k] = ukf.x
    return mu, (time.perf_counter() - t0) / len(samples)


# --- the comparison -----------------------------------------------------------------------

def compare(rows: list[dict], repeats: int = 5, workdir: str | None = None) -> dict:
    """Runs both filters on `rows`; returns the differences and the speed ratio."""
    workdir = workdir or tempfile.mkdtemp(prefix="peer-ukf-")
    inputs_csv = os.path.join(workdir, "inputs.csv")
    write_inputs(rows, inputs_csv)
    settings, table, rust_seconds = run_rust(inputs_csv, os.path.join(workdir, "rust_ukf"), repeats)
    model = MeasurementModel(settings["vehicle"], settings["dt"])
    samples = [model.step(u) for u in rows]
    h_rust = table[:, :12].reshape(-1, 3, 4)
    h_err = float(np.max(np.abs(np.array([s[0] for s in samples]) - h_rust)) / np.max(np.abs(h_rust)))
    y_err = float(np.max(np.abs(np.array([s[2] for s in samples]) - table[:, 12:15])))
    runs = [run_filterpy(settings, samples) for _ in range(repeats)]
    mu_py = runs[0][0]
    py_seconds = float(np.median([r[1] for r in runs]))
    mu_rust = table[:, 15:19]
    return {
        "samples": len(rows),
        "mu_max_abs_diff": float(np.max(np.abs(mu_py - mu_rust))),
        "mu_final_rust": mu_rust[-1].tolist(),
        "mu_final_filterpy": mu_py[-1].tolist(),
        "mu_range_rust": [float(mu_rust.min()), float(mu_rust.max())],
        "h_max_rel_diff": h_err,
        "y_max_abs_diff": y_err,
        "speed_ratio_filterpy_over_rust": py_seconds / rust_seconds,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=13.0, help="simulated seconds of S1 (13 = the whole manoeuvre)")
    ap.add_argument("--repeats", type=int, default=5, help="timing repeats per side (median)")
    args = ap.parse_args(argv)
    rows = plant_inputs(args.duration)
    res = compare(rows, args.repeats)
    for k, v in res.items():
        print(f"{k}: {v}")
    ok = res["mu_max_abs_diff"] <= MU_TOLERANCE
    print(f"cross-check {'PASSED' if ok else 'FAILED'}: max |mu_filterpy - mu_rust| = {res['mu_max_abs_diff']:.3e} (tolerance {MU_TOLERANCE:g})")
    print(f"speed ratio filterpy / Rust (one predict + update): {res['speed_ratio_filterpy_over_rust']:.0f}x")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

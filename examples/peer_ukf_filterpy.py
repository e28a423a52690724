"""Peer comparison: our plain UKF (Rust, filterType 0) against the same 4-state friction UKF
written with filterpy (pinned in requirements.txt), on identical inputs.

    .venv/bin/python examples/peer_ukf_filterpy.py [--duration 13] [--repeats 5]

1. Inputs: the roadsim plant (force mode, `sim` sensor noise) drives the paper's S1 manoeuvre
   (50 km/h, μ = 0.85, δ = 0 → 2.22° → 11.11°); the sensor rows are written to a CSV.
2. Rust: `cargo run --release --example ukf_trajectory` runs the estimator's own MuFilter with
   the estimator's own measurement model (`vehicle::Measurement`, as `Estimator::step_aukf`
   uses it) on them and writes its settings (Q, R, P0, x0, α/β/κ, bounds, model parameters)
   and per sample H, y, R and the μ's.
3. filterpy: `UnscentedKalmanFilter` + `MerweScaledSigmaPoints` with those settings, the
   measurement model re-implemented here in numpy from the method notes and docs/method.md
   (loads, slip angles and ratios, the online slip-error covariance, James–Stein shrinkage,
   the 3-point unscented mean of Dugoff F0 for H and its slope/curvature terms for R), on the
   same inputs.
4. Prints the largest μ difference (must be ≤ 1e-6), the largest relative H and R
   differences, and the speed ratio filterpy / Rust of one R + predict + update (medians over
   the repeats).

What makes it apples to apples (each is what our UKF does, added to filterpy around its
predict/update, not a change to filterpy):
- the model is the estimator's: H at the low-passed operating point, R = nominal + the slip
  errors' effect on H μ at the current μ's, set before each step, and a process of a common
  random walk plus a wheel split that decays by `decay` per sample;
- the update's sigma points are redrawn from P_{k|k-1}: filterpy 2.0's predict() already
  does this (`sigmas_f = sigma_points(x, P)` after the transform), as ours does;
- after each update our filter clamps μ to [muMin, muMax] and projects P onto eigenvalues in
  [0, p_max] (`clamp_and_project`); filterpy has neither, so they are applied after update();
- no excitation gate: the Rust example, too, runs predict + update on every sample.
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

from roadsim.sensors import SIGNALS  # the FMU's inputs, in modelDescription order

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Tolerance of the cross-check: both sides do the same arithmetic in a different order
# (numpy's inv vs our Cholesky solve, LAPACK's vs our eigen-decomposition, numpy's matrix
# products in R), so they may differ by rounding, amplified at most mildly by a contracting
# filter and a model that is continuous in its inputs (clamps, max(0, ·), Dugoff's saturation
# are kinks, not jumps): the bound is 1e-6, eight orders above the ~1e-14 this
# reaches, and three below the 9e-4 that leaving out the smallest model term (the curvature
# part of R) costs.
MU_TOLERANCE = 1.0e-6

MAX_SLIP_RATIO = 0.95  # src/estimator/tire/force.rs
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
    """(settings, per-sample table [H(12), y(3), R(9, row-major), μ(4)], seconds per
    R + predict + update)."""
    cmd = ["cargo", "run", "--quiet", "--release", "--example", "ukf_trajectory", "--",
           inputs_csv, prefix, str(repeats)]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    seconds = float(out.split()[1])
    with open(prefix + ".json") as fh:
        settings = json.load(fh)
    table = np.loadtxt(prefix + ".csv", delimiter=",", skiprows=1, ndmin=2)
    return settings, table, seconds


# --- measurement model, re-implemented from the method notes (§2–3) and docs/method.md ----

def dugoff_mu1(fz, cx, cy, lam, alpha):
    """Dugoff forces at μ = 1 (F0), elementwise over numpy arrays of the wheels."""
    lam = np.clip(lam, -MAX_SLIP_RATIO, MAX_SLIP_RATIO)
    fz = np.maximum(fz, 0.0)
    tan_a = np.tan(alpha)
    one_minus = 1.0 - lam
    demand = np.sqrt(cx * cx * lam * lam + cy * cy * tan_a * tan_a)
    live = demand > F64_MIN_POSITIVE
    big_l = fz * one_minus / (2.0 * np.where(live, demand, 1.0))
    f = np.where(big_l < 1.0, big_l * (2.0 - big_l), 1.0)
    fx = np.where(live, cx * lam / one_minus * f, 0.0)
    fy = np.where(live, cy * tan_a / one_minus * f, 0.0)
    return fx, fy


class MeasurementModel:
    """y = [a_x, a_y, ṙ] = H μ + v, v ~ N(0, R(μ)), as docs/method.md describes it:
    - loads, slip angles and slip ratios at the 50 ms low-passed operating point (a_x, a_y, r,
      v_x, wheel speeds), δ and β raw; ṙ from the backward-Euler filtered derivative;
    - the slip ratios' error covariance C estimated online: the 1 s exponentially weighted
      covariance of the raw-minus-low-passed slips (bias-corrected for the start-up), times
      a/(2(1−a)²) with a = dt/(τ+dt), plus slipRatioNoise² common to all wheels;
    - positive-part James–Stein shrinkage of the slips toward 0 with prior variance
      λ² − (3σ)²: posterior mean λ s²/(s² + σ²), C scaled by √(s²/(s² + σ²)) per wheel;
    - F0 at λ and λ ± √3σ: H from the 3-point mean F0 + (F+ + F− − 2F0)/6, and R's extra
      part (S D) C (S D)ᵀ + (K D)(K D)ᵀ at D = diag(μ), with S from the secant slopes
      (F+ − F−)/(2√3σ) and K from the curvature parts (F+ + F− − 2F0)/√18.
    Below minSpeed H = 0, R nominal and the covariance estimate does not advance."""

    OP_SIGNALS = ("longitudinalAcceleration", "lateralAcceleration", "yawRate", "vehicleSpeed",
                  "wheelSpeedFL", "wheelSpeedFR", "wheelSpeedRL", "wheelSpeedRR")
    WHEEL_SPEEDS = ("wheelSpeedFL", "wheelSpeedFR", "wheelSpeedRL", "wheelSpeedRR")

    def __init__(self, v: dict, dt: float):
        self.v, self.dt = v, dt
        half = 0.5 * v["track"]
        self.pos_x = np.array([v["a"], v["a"], -v["b"], -v["b"]])
        self.pos_y = np.array([half, -half, half, -half])
        self.front = np.array([1.0, 1.0, 0.0, 0.0])
        self.op = None
        self.last_rate = None
        self.yaw_acc = 0.0
        self.c_sum = np.zeros((4, 4))
        self.c_weight = 0.0

    def _loads(self, ax, ay):
        v = self.v
        wb, m, h = v["a"] + v["b"], v["mass"], v["h_cg"]
        front = m * (v["gravity"] * v["b"] - ax * h) / wb
        rear = m * (v["gravity"] * v["a"] + ax * h) / wb
        lat_f = m * ay * h * v["b"] / (v["track"] * wb)
        lat_r = m * ay * h * v["a"] / (v["track"] * wb)
        fz = np.array([0.5 * front - lat_f, 0.5 * front + lat_f, 0.5 * rear - lat_r, 0.5 * rear + lat_r])
        return np.maximum(fz, 0.0)

    def _slips(self, d, beta, vx, r, omega):
        """(slip angles, slip ratios) of the four wheels."""
        steer = self.front * d
        wvx = vx - r * self.pos_y
        wvy = vx * math.tan(beta) + r * self.pos_x
        alpha = np.where(wvx > 0.0, steer - np.arctan(wvy / np.where(wvx > 0.0, wvx, 1.0)), 0.0)
        v_w = wvx * np.cos(steer) + wvy * np.sin(steer)
        v_r = omega * self.v["wheel_radius"]
        scale = np.maximum(v_r, v_w)
        ratio = (v_r - v_w) / np.where(scale > 1e-3, scale, 1.0)
        lam = np.where(scale > 1e-3, np.clip(ratio, -MAX_SLIP_RATIO, MAX_SLIP_RATIO), 0.0)
        return alpha, lam

    def _matrix(self, d, fx, fy):
        """Columns [F_X/m, F_Y/m, (x F_Y − y F_X)/I_z] of the wheel forces rotated by their steer."""
        steer = self.front * d
        s, c = np.sin(steer), np.cos(steer)
        big_x, big_y = fx * c - fy * s, fx * s + fy * c
        yaw = (self.pos_x * big_y - self.pos_y * big_x) / self.v["i_z"]
        return np.vstack([big_x / self.v["mass"], big_y / self.v["mass"], yaw])

    def _slip_cov(self, residual):
        v, dt = self.v, self.dt
        w = dt / (v["slip_noise_window"] + dt)
        self.c_sum = self.c_sum * (1.0 - w) + np.outer(residual, residual) * w
        self.c_weight = self.c_weight * (1.0 - w) + w
        a = dt / (v["load_tau"] + dt)
        return self.c_sum / self.c_weight * (a / (2.0 * (1.0 - a) * (1.0 - a))) + v["slip_noise"] ** 2

    def _shrink(self, lam, cov):
        var = np.maximum(np.diag(cov), 0.0)
        prior = np.maximum(lam * lam - self.v["slip_resolved_sigmas"] ** 2 * var, 0.0)
        total = prior + var
        live = total > 0.0
        total = np.where(live, total, 1.0)
        scale = np.where(live, np.sqrt(prior / total), 1.0)
        return np.where(live, lam * prior / total, lam), cov * np.outer(scale, scale)

    def step(self, u: dict):
        """(H, S, K, C, y) of one sample; S, K, C are None below minSpeed."""
        v, dt = self.v, self.dt
        raw = np.array([u[k] for k in self.OP_SIGNALS])
        if self.op is None:
            self.op = raw
        else:
            tau = v["load_tau"]
            self.op = (tau * self.op + dt * raw) / (tau + dt)
        r_meas = u["yawRate"]
        if self.last_rate is None:
            self.yaw_acc = 0.0
        else:
            tau = v["yaw_acc_tau"]
            self.yaw_acc = (tau * self.yaw_acc + (r_meas - self.last_rate)) / (tau + dt)
        self.last_rate = r_meas
        y_meas = np.array([u["longitudinalAcceleration"], u["lateralAcceleration"], self.yaw_acc])
        ax, ay, r, vx = self.op[:4]
        if not (u["vehicleSpeed"] >= v["v_min"] and vx > 0.0):
            return np.zeros((3, 4)), None, None, None, y_meas
        d, beta = u["frontWheelAngle"], u["sideslipAngle"]
        alpha, lam = self._slips(d, beta, vx, r, self.op[4:])
        _, lam_raw = self._slips(d, beta, u["vehicleSpeed"], r_meas, np.array([u[k] for k in self.WHEEL_SPEEDS]))
        lam, cov = self._shrink(lam, self._slip_cov(lam_raw - lam))
        h = math.sqrt(3.0) * np.sqrt(np.maximum(np.diag(cov), 0.0))
        loads = self._loads(ax, ay)

        def f0(slip):
            return np.array(dugoff_mu1(loads, v["c_x"], v["c_y"], slip, alpha))

        mid, hi, lo = f0(lam), f0(lam + h), f0(lam - h)
        q = hi + lo - 2.0 * mid
        slope = np.where(h > 0.0, (hi - lo) / (2.0 * np.where(h > 0.0, h, 1.0)), 0.0)
        return (self._matrix(d, *(mid + q / 6.0)), self._matrix(d, *slope),
                self._matrix(d, *(q / math.sqrt(18.0))), cov, y_meas)


def measurement_noise(r_nominal, sample, mu):
    """R at the wheel μ's: nominal + the slip errors' effect on H μ."""
    _, s, k, c, _ = sample
    if s is None:
        return r_nominal
    sd, kd = s * mu, k * mu  # · diag(μ)
    return r_nominal + sd @ c @ sd.T + kd @ kd.T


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


def run_filterpy(settings: dict, samples: list, noise=measurement_noise) -> tuple[np.ndarray, np.ndarray, float]:
    """μ after every update, the R each update used, and the seconds of one step: R at the
    current μ's (by `noise`), predict, update, clamp/projection."""
    ukf = make_filterpy(settings)
    r_nominal = ukf.R.copy()
    mu = np.empty((len(samples), 4))
    r_used = np.empty((len(samples), 3, 3))
    t0 = time.perf_counter()
    for k, sample in enumerate(samples):
        ukf.R = r_used[k] = noise(r_nominal, sample, ukf.x)
        ukf.predict()
        ukf.update(sample[4], hx=lambda x, h=sample[0]: h @ x)
        clamp_and_project(ukf, settings)
        mu[k] = ukf.x
    return mu, r_used, (time.perf_counter() - t0) / len(samples)


# --- the comparison -----------------------------------------------------------------------

def compare(rows: list[dict], repeats: int = 5, workdir: str | None = None, noise=measurement_noise) -> dict:
    """Runs both filters on `rows`; returns the differences and the speed ratio. `noise`
    replaces the peer's R (the test uses it to show that a model difference is caught)."""
    workdir = workdir or tempfile.mkdtemp(prefix="peer-ukf-")
    inputs_csv = os.path.join(workdir, "inputs.csv")
    write_inputs(rows, inputs_csv)
    settings, table, rust_seconds = run_rust(inputs_csv, os.path.join(workdir, "rust_ukf"), repeats)
    model = MeasurementModel(settings["vehicle"], settings["dt"])
    samples = [model.step(u) for u in rows]
    h_rust = table[:, :12].reshape(-1, 3, 4)
    r_rust = table[:, 15:24].reshape(-1, 3, 3)
    mu_rust = table[:, 24:28]
    h_err = float(np.max(np.abs(np.array([s[0] for s in samples]) - h_rust)) / np.max(np.abs(h_rust)))
    y_err = float(np.max(np.abs(np.array([s[4] for s in samples]) - table[:, 12:15])))
    runs = [run_filterpy(settings, samples, noise) for _ in range(repeats)]
    mu_py, r_py = runs[0][0], runs[0][1]
    py_seconds = float(np.median([r[2] for r in runs]))
    r_scale = np.max(np.abs(r_rust), axis=(1, 2))
    r_nominal = np.diag(matrix(settings, "R", 3))
    return {
        "samples": len(rows),
        "mu_max_abs_diff": float(np.max(np.abs(mu_py - mu_rust))),
        "mu_final_rust": mu_rust[-1].tolist(),
        "mu_final_filterpy": mu_py[-1].tolist(),
        "mu_range_rust": [float(mu_rust.min()), float(mu_rust.max())],
        "h_max_rel_diff": h_err,
        "y_max_abs_diff": y_err,
        "r_max_rel_diff": float(np.max(np.max(np.abs(r_py - r_rust), axis=(1, 2)) / r_scale)),
        # How much of R the slip error makes up (per row a_x, a_y, ṙ: largest share of the
        # diagonal over the run): a model without the slip terms would show 0 here.
        "r_slip_share_max": (1.0 - r_nominal / np.diagonal(r_rust, axis1=1, axis2=2)).max(axis=0).tolist(),
        "rust_step_seconds": rust_seconds,
        "filterpy_step_seconds": py_seconds,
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
    print(f"cross-check {'PASSED' if ok else 'FAILED'}: max |mu_filterpy - mu_rust| = "
          f"{res['mu_max_abs_diff']:.3e} (tolerance {MU_TOLERANCE:g})")
    print(f"speed ratio filterpy / Rust (one R + predict + update): {res['speed_ratio_filterpy_over_rust']:.0f}x")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

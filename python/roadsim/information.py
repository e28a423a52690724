"""The information reference (docs/method.md#information-reference): how much the signals the
FMU receives say about μ, from the plant's truth, per path; the ceiling no estimator can pass.

Per sample the FMU receives (one per host step h), with s = ∂y/∂μ from the plant's
`mu_sensitivity()` (roadsim.plant: every wheel's μ perturbed, slips and loads held):

    J = Σ over the path's window of sᵀ R⁻¹ s,    observable where 2/√J ≤ OBSERVABLE · μ.

- *AUKF path*, y = (a_x, a_y, r): a_x and a_y with the preset's σ, white. The FMU receives the
  yaw rate r, not ṙ; the estimator differentiates it (s/(τs + 1), τ = `yawAccFilterTime`).
  A derivative's noise has no power at zero frequency (its long-run variance is 0), so no
  white-equivalent variance of ṙ exists independent of the window. The information is that
  of the yaw-rate samples themselves: over a window of m samples with r_i = r_0 + μ·S_i,
  S_i = ∫ ∂ṙ/∂μ dt (the 1 ms truth, integrated to sample i) and the initial yaw rate r_0 (and
  the gyro bias with it) a free nuisance,

      J_r = (Σ S_i² − (Σ S_i)²/m) / σ_r².

  For constant ∂ṙ/∂μ = s over a window T this is m s² · T²/(12 σ_r²)·(1 − 1/m²): the yaw
  channel is white-equivalent to R_ṙ = 12 σ_r²/T², which the estimator's filtered derivative
  (one 20 ms window, its own `measNoiseYawAcc` = 1 rad²/s⁴) does not reach.
  Window: the AUKF is a random walk of `processNoiseMu` per `internalStepSize` (q per second);
  information older than T_a = (OBSERVABLE/2 · μ)²/q is forgotten by the time the walk has
  added the variance the observability limit allows. A steady information rate j then passes
  the limit over T_a exactly when the random-walk Kalman filter's own steady variance √(q/j)
  does, so T_a is the AUKF's effective memory at the limit. The Sage–Husa Q̂ ≥ Q only
  shortens it; the nominal Q gives the upper bound.
- *Rack path*, y = F_e: R is the ESO's stated long-run (white-equivalent) force variance for
  the rack μ's mean at the host step and torque input (`ObserverDesign::force_long_run_variance`,
  from `examples/eso_force_noise.rs`). At a held host step it depends on the held torque's
  error D the estimator learns (`rack/held_torque.rs`): emulated here from the torque samples the FMU
  receives, as a 1 s log mean of ΔT² less the current-sense noise, rounded up to the design's
  grid (without its 0.1 s check and down-margin). The observed force scatter that widens a
  learned design is not counted (it is model error). Window: the rack μ's exponential mean of
  `rack::windows::averaging_time` T_r = max(0.1 s, 20 h), whose weights hold the information of
  2T_r/h − 1 samples (the inverse of their Σw²).

Model error (tire curve, table, steering geometry) is not counted, and the sensitivity holds
the state, so this is an upper bound on what any estimator could validate.
"""
from __future__ import annotations

import json
import math
import subprocess
from collections.abc import Sequence

import numpy as np

from .model_description import ROOT

# `mu_sensitivity`'s outputs, keyed as the truth log names them: ∂/∂μ of a_x, a_y [m/s²],
# the yaw acceleration ṙ [rad/s²] and the rack force F_e [N].
SENSITIVITIES = ("dAxDmu", "dAyDmu", "dYawAccDmu", "dRackForceDmu")
# Its step in μ. The forces are smooth in μ but for kinks (full sliding, a clamp), where a
# central difference averages the two one-sided slopes over ±MU_EPS; away from them its
# truncation error is O(MU_EPS²) relative (1e-8), its rounding error about 1e-16/MU_EPS
# (1e-12) of the force, and 1e-4 is 0.1 % of the lowest campaign road (0.1).
MU_EPS = 1e-4
# Observable where 2/√J ≤ OBSERVABLE · μ (2σ within 5 %, the estimator's `maxValidRelStd`).
OBSERVABLE = 0.05
# The rack μ's averaging (rack/windows.rs: AVERAGING_TIME, MIN_SAMPLES).
RACK_AVERAGING_TIME = 0.1
RACK_MIN_SAMPLES = 20
# rack/held_torque.rs: E[ln z²] for z ~ N(0, 1), and the learning time [s].
LOG_CHI2_1_MEAN = -1.270362845461478
HELD_LEARNING_TIME = 1.0
PATHS = ("aukf", "rack")
# The published `segment` values each path's validity counts under: in the blend both
# sources have weight, and the fused μ is valid only if both are, so a valid blend sample is
# valid for both paths.
PATH_SEGMENTS = {"aukf": (0, 1), "rack": (1, 2)}

_ESO_CACHE: dict[tuple, dict] = {}
ESO_BINARY = ROOT / "target" / "release" / "examples" / "eso_force_noise"


def eso_force_noise(parameters: dict, host_steps: Sequence[float]) -> dict:
    """The ESO's stated long-run force variance per (host step, torque input) and held-torque
    grid level, for the estimator parameters `parameters` (numbers and Booleans; others are
    ignored): `examples/eso_force_noise.rs`'s JSON, run once per parameter set and cached."""
    args = sorted(f"{k}={str(v).lower() if isinstance(v, bool) else repr(float(v))}"
                  for k, v in parameters.items() if isinstance(v, (bool, int, float)))
    key = (tuple(args), tuple(host_steps))
    if key not in _ESO_CACHE:
        if not _ESO_CACHE:
            # Once per process: cargo rebuilds a binary older than the estimator's source, so
            # the stated noise is this checkout's, never a stale build's.
            subprocess.run(["cargo", "build", "--release", "--example", "eso_force_noise"], cwd=ROOT,
                           check=True, capture_output=True)
        out = subprocess.run([str(ESO_BINARY), "--steps", ",".join(f"{h:g}" for h in host_steps), *args],
                             check=True, capture_output=True, text=True).stdout
        _ESO_CACHE[key] = json.loads(out)
    return _ESO_CACHE[key]


def _design(noise: dict, host_step: float, torque: str) -> dict:
    for d in noise["designs"]:
        if math.isclose(d["host_step"], host_step, rel_tol=1e-9) and d["torque"] == torque:
            return d
    raise KeyError(f"no ESO design for {host_step} s, torque {torque}")


def held_levels(torques: np.ndarray, dt: float, sigma_tm: float, share: float, grid: Sequence[float]) -> np.ndarray:
    """Per received sample, the index into `grid` (the design's held-torque variances) the
    estimator's learning hands on: D = exp(1 s log mean of ΔT² − E ln χ²₁) − 2 σ_Tm² · share,
    rounded up to the grid (rack/held_torque.rs, without its check interval and down-margin)."""
    grid = np.asarray(grid)
    unit = sigma_tm ** 2
    out = np.zeros(torques.size, dtype=int)
    log_mean, learned = 0.0, 0.0
    for i in range(1, torques.size):
        sample = math.log(max((torques[i] - torques[i - 1]) ** 2, 1e-300)) - LOG_CHI2_1_MEAN
        log_mean += dt / min(learned + dt, HELD_LEARNING_TIME) * (sample - log_mean)
        learned += dt
        d = math.exp(log_mean) - 2.0 * unit * share
        if d > unit:
            level = unit * 2.0 ** math.ceil(math.log2(d / unit))
            out[i] = min(int(np.searchsorted(grid, level * (1 - 1e-9))), grid.size - 1)
    return out


def _window_sum(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Σ of x over the last m[k] entries ending at each k (fewer at the start)."""
    c = np.concatenate(([0.0], np.cumsum(x)))
    k = np.arange(1, x.size + 1)
    return c[k] - c[np.maximum(k - m, 0)]


def aukf_information(sens: dict, recv: np.ndarray, mu: np.ndarray, step: float, host_step: float,
                     sigma: tuple[float, float, float], q_rate: float) -> np.ndarray:
    """J of the AUKF path at each received sample `recv` (indices into the 1 ms truth `sens`):
    a_x, a_y and the yaw-rate samples (σ = (σ_ax, σ_ay, σ_r)) over the memory T_a(μ)."""
    m = np.maximum(np.rint((0.5 * OBSERVABLE * mu[recv]) ** 2 / q_rate / host_step), 1).astype(int)
    acc = sens["dAxDmu"][recv] ** 2 / sigma[0] ** 2 + sens["dAyDmu"][recv] ** 2 / sigma[1] ** 2
    s = np.cumsum(sens["dYawAccDmu"]) * step  # ∂r/∂μ up to each sample, less a constant
    s = s[recv]
    n = np.minimum(m, np.arange(1, recv.size + 1))
    s1, s2 = _window_sum(s, m), _window_sum(s * s, m)
    yaw = np.maximum(s2 - s1 * s1 / n, 0.0) / sigma[2] ** 2
    return _window_sum(acc, m) + yaw


def rack_information(sens: dict, recv: np.ndarray, host_step: float, variance: np.ndarray) -> np.ndarray:
    """J of the rack path at each received sample: F_e with the ESO's stated long-run variance
    `variance` (per received sample) over the rack mean's 2T_r/h − 1 samples."""
    t_r = max(RACK_AVERAGING_TIME, RACK_MIN_SAMPLES * host_step)
    m = max(int(round(2.0 * t_r / host_step - 1.0)), 1)
    return _window_sum(sens["dRackForceDmu"][recv] ** 2 / variance, np.full(recv.size, m))


def reference(res, sigma: tuple[float, float, float], parameters: dict, host_step: float,
              torque: str = "sample") -> dict:
    """J and observability per path at every logged sample of a run `res` (roadsim.driver
    Results with sensitivities): the last received sample's (the FMU holds between). `sigma`:
    the preset's σ of a_x, a_y and the yaw rate; `parameters`: the FMU's (defaults for the
    rest)."""
    from .params import estimator_defaults

    p = {**estimator_defaults(), **parameters}
    step = res.step
    n = res.time.size
    every = max(int(round(host_step / step)), 1)
    recv = np.arange(0, n, every)
    mu = res.truth["mu"]
    sens = {k: res.truth[k] for k in SENSITIVITIES}
    tick = p["internalStepSize"]
    j_a = aukf_information(sens, recv, mu, step, host_step, sigma, p["processNoiseMu"] / tick)
    names = ("esoMotorAngleNoise", "esoRackPositionNoise", "esoMotorTorqueNoise", "esoForceRateNoise",
             "motorInertia", "motorDamping", "shaftStiffness", "gearboxRatio", "pinionRadius", "rackMass",
             "rackDamping", "internalStepSize")
    noise = eso_force_noise({k: p[k] for k in names}, (host_step,))
    design = _design(noise, host_step, torque)
    variances = np.asarray(design["long_run_variance"])
    levels = np.zeros(recv.size, dtype=int)
    if variances.size > 1 and p.get("esoHeldInput", 1.0):
        tq = res.inputs["motorTorque"]
        if torque == "mean":
            c = np.concatenate(([0.0], np.cumsum(tq)))
            tq_recv = (c[recv + 1] - c[np.maximum(recv + 1 - every, 0)]) / np.minimum(recv + 1, every)
        else:
            tq_recv = tq[recv]
        share = 1.0 / every if torque == "mean" else 1.0
        levels = held_levels(tq_recv, host_step, noise["sigma_torque"], share, design["held_var"])
    j_r = rack_information(sens, recv, host_step, variances[levels])
    hold = np.arange(n) // every
    out = {"J_aukf": j_a[hold], "J_rack": j_r[hold]}
    limit = (2.0 / (OBSERVABLE * mu)) ** 2
    for path in PATHS:
        out[f"observable_{path}"] = out[f"J_{path}"] >= limit
    return out


def coverage(ref: dict, valid: np.ndarray, segment: np.ndarray) -> dict:
    """Per path and for either path: samples observable, of them published by the path
    (`segment` in `PATH_SEGMENTS`) and valid on it, valid on the path, and valid on it while not
    observable (a confidence the signals cannot carry). Counts, so that runs add up."""
    out = {}
    for path in (*PATHS, "either"):
        if path == "either":
            obs = ref["observable_aukf"] | ref["observable_rack"]
            published = np.ones_like(valid)
        else:
            obs = ref[f"observable_{path}"]
            published = np.isin(segment, PATH_SEGMENTS[path])
        on = valid & published
        out[path] = dict(observable=int(obs.sum()), published=int((obs & published).sum()),
                         covered=int((obs & on).sum()), valid=int(on.sum()),
                         valid_unobservable=int((on & ~obs).sum()))
    return out

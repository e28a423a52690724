"""Rack-force table calibration: `python -m roadsim.calibrate --fmu FMU --out TABLE [--mode peak|force]`.

For each speed 0–120 km/h (5 km/h steps) and μ ∈ {0.2, 0.4, 0.6, 0.8, 1.0}, the plant drives
at constant speed while δ is swept slowly from 0 to δ_max(v) and back; the FMU's `rackForce`
output (the ESO estimate, as in the paper) is recorded against the measured δ, each branch
smoothed and resampled onto the shared angle grid, and the two branches averaged. The result
matches held steady states within 8 N at 50 km/h (force plant, 2.78–11.11°, μ 0.85 and 0.32).

- δ_max(v) = min(15°, 2 g · L / v²): the linear-bicycle angle for 2 g, where every front tire is
  deep in saturation. Beyond it the car would only plough; the curve is held flat there.
- The fast part of the sweep takes SWEEP_TIME whatever the speed, so it is equally
  quasi-static in lateral acceleration (2 g in 8 s per branch); around the tire peak
  (BAND) it is SLOW times slower.
- At 0 km/h the car stands still: the plant has no bore/scrub torque model, so the rack force is
  the μ-independent kingpin weight-jacking moment plus rack damping. The five curves then
  coincide and the table says, correctly, that μ is not identifiable from the rack at standstill
  (the estimator also holds μ below minSpeed).
- Sensors are exact (`none` preset) and nothing is random: the output is deterministic.
- The FMU runs with a minimal bootstrap table (rackTableFile): the ESO's rackForce does not
  depend on the table, and the shipped table must not feed into its own calibration.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from multiprocessing import Pool

import numpy as np

from .params import PlantParams
from .plant import VehiclePlant
from .scenario import DEG, KMH, Scenario, constant

SPEEDS_KMH = tuple(range(0, 125, 5))
MUS = (0.2, 0.4, 0.6, 0.8, 1.0)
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
HOLD = 0.3
SETTLE = 0.2
OVERSHOOT = 0.05
STEP = 1e-3
# Speed-loop bandwidth [1/s] of the calibration rig. The plant's road loop (1/s) lets vx drift
# by up to 0.25 m/s during the sweep, and differently on the two branches (the drift builds up
# along the sweep: small δ is early on the way up, late on the way down): +33 N on the down
# branch, +16 N on the mean at 2.78°, 50 km/h, μ 0.85. A stiff loop holds vx like a dynamometer;
# the steady state it converges to is the same (vx = set speed).
SPEED_BANDWIDTH = 20.0
# Centred moving average before resampling [s]: the SbW position loop chatters at 200 Hz while
# tracking a ramp and the ESO output carries it (±19 N); one sample per grid angle aliases that
# into a ±19 N ripple over δ that the branch average does not cancel. 0.1 s = 20 chatter periods.
SMOOTH = 0.1
DIGITS = 3  # force rounding in the JSON [N]: 1 mN, far below rackForceResolution (40 N)

_BOOTSTRAP = {
    "format": "road-adhesion-rack-table", "version": 1,
    "description": "calibration bootstrap: the ESO rackForce output does not depend on this table",
    "mu": [0.2, 1.0], "speeds": [0.0], "angles": [0.0, 0.2], "force": [[[0.0, 100.0], [0.0, 500.0]]],
}


def sweep_limit(speed: float, p: PlantParams) -> float:
    if speed <= 0.0:
        return ANGLE_MAX
    return min(ANGLE_MAX, 2.0 * p.gravity * p.wheelbase / speed**2)


def calibration_params(tire_file: str | None = None) -> PlantParams:
    return PlantParams.from_estimator(speed_kp=2.0 * SPEED_BANDWIDTH, speed_ki=SPEED_BANDWIDTH**2,
                                      tire_file=tire_file)


def bootstrap_table(directory: str) -> str:
    path = os.path.join(directory, "bootstrap_rack_table.json")
    with open(path, "w") as fh:
        json.dump(_BOOTSTRAP, fh)
    return path


class Sweep:
    """δ(t): d_lo until t0, up to d_hi, hold `hold`, back to d_lo (mirror image), then d_lo.

    The rate is `rate` except inside `band` (an angle interval), where it is rate / SLOW."""

    def __init__(self, t0: float, d_lo: float, d_hi: float, rate: float, band, hold: float):
        a, b = (min(max(x, d_lo), d_hi) for x in band)
        knots = np.array([d_lo, a, b, d_hi])
        dt = np.diff(knots) / rate * np.array([1.0, SLOW, 1.0])
        up = t0 + np.concatenate(([0.0], np.cumsum(dt)))
        self.t_top = up[-1]
        self.t_end = 2.0 * up[-1] + hold - t0
        self.t = np.concatenate((up, self.t_end - up[::-1]))
        self.d = np.concatenate((knots, knots[::-1]))

    def __call__(self, t: float) -> float:
        return float(np.interp(t, self.t, self.d))


def _smooth(x, n):
    return np.convolve(x, np.full(n, 1.0 / n), mode="valid")


def _branch(delta, force, grid):
    order = np.argsort(delta, kind="stable")
    return np.interp(grid, delta[order], force[order])  # flat beyond the largest δ reached


def sweep(fmu_path: str, speed: float, mu: float, mode: str, table_path: str,
          parameters: dict | None = None, tire_file: str | None = None) -> np.ndarray:
    """ESO rack force on ANGLES for one (speed, μ): slow up-and-down δ sweep, the two branches
    averaged (the vehicle's and the observer's lag shift them in opposite directions and cancel
    to first order; the ESO alone reads ∓17 N at 2°/s), resampled, held flat past δ_max."""
    from .driver import run_scenario

    plant = VehiclePlant(calibration_params(tire_file), mode=mode)
    p = plant.p
    d_max = sweep_limit(speed, p)
    # Start and end a little below 0 and turn a little above d_max, so every grid angle lies
    # inside both branches (not at a turnaround, where the lags do not cancel).
    lo, hi = -OVERSHOOT * d_max, (1 + OVERSHOOT) * d_max
    band = [k * mu * p.gravity * p.wheelbase / speed**2 for k in BAND] if speed > 0.0 else [hi, hi]
    prof = Sweep(SWEEP_START, lo, hi, (hi - lo) / (SWEEP_TIME / 2.0), band, HOLD)
    sc = Scenario(name=f"cal-{speed:.3f}-{mu}", duration=prof.t_end + SETTLE,
                  speed=speed, delta=prof, mu=constant(mu), preset="none")
    params = {"rackTableFile": table_path}
    params.update(parameters or {})
    res = run_scenario(fmu_path, plant, sc, STEP, params)
    t = res.time
    delta, force = res.inputs["frontWheelAngle"], res.outputs["rackForce"]
    up = (t >= SWEEP_START) & (t < prof.t_top)
    down = (t >= prof.t_top + HOLD) & (t < prof.t_end)
    n = int(round(SMOOTH / STEP))
    curve = 0.5 * sum(_branch(_smooth(delta[b], n), _smooth(force[b], n), ANGLES) for b in (up, down))
    return np.round(curve, DIGITS)


def _task(args):
    i, j, fmu_path, speed, mu, mode, table_path, tire_file = args
    return i, j, sweep(fmu_path, speed, mu, mode, table_path, tire_file=tire_file)


def calibrate(fmu_path: str, mode: str = "peak", processes: int = 2, speeds_kmh=SPEEDS_KMH,
              mus=MUS, progress: bool = True, tire_file: str | None = None) -> dict:
    """The table as a dict in the core's JSON format (resources/README.md)."""
    from tqdm import tqdm

    speeds = [round(v * KMH, 6) for v in speeds_kmh]
    force = [[None] * len(mus) for _ in speeds]
    with tempfile.TemporaryDirectory(prefix="roadsim-cal-") as tmp:
        table_path = bootstrap_table(tmp)
        tasks = [(i, j, fmu_path, v, mu, mode, table_path, tire_file)
                 for i, v in enumerate(speeds) for j, mu in enumerate(mus)]
        with Pool(processes) as pool:
            it = pool.imap_unordered(_task, tasks)
            for i, j, curve in tqdm(it, total=len(tasks), disable=not progress, desc=f"calibrate ({mode})"):
                force[i][j] = curve.tolist()
    return {
        "format": "road-adhesion-rack-table",
        "version": 1,
        "description": (f"roadsim plant{' on ' + os.path.basename(tire_file) if tire_file else ''}, "
                        f"tire mode '{mode}': ESO rackForce of the FMU vs delta, slow sweep "
                        f"up and down to min(15 deg, 2g*L/v^2) in {SWEEP_TIME:g} s, {SLOW:g}x slower where "
                        f"v^2*delta/L is in {BAND[0]:g}-{BAND[1]:g} mu*g, speed loop {SPEED_BANDWIDTH:g}/s, "
                        f"branches smoothed over {SMOOTH:g} s and averaged, held flat beyond; "
                        f"`python -m roadsim.calibrate --mode {mode}"
                        + (f" --tire-file {os.path.basename(tire_file)}" if tire_file else "")
                        + ("" if tuple(speeds_kmh) == SPEEDS_KMH
                           else f" --speeds-kmh {','.join(f'{v:g}' for v in speeds_kmh)}") + "`"),
        "mu": list(mus),
        "speeds": speeds,
        "angles": ANGLES.tolist(),
        "force": force,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roadsim.calibrate", description=__doc__.split("\n")[0])
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    ap.add_argument("--out", default="resources/rack_table.json")
    ap.add_argument("--mode", choices=("peak", "force"), default="peak")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--tire-file", default=None, help="plant tires from this .tir (roadsim.tir)")
    ap.add_argument("--speeds-kmh", default=None, help="comma-separated speeds (default 0-120 in 5)")
    args = ap.parse_args(argv)
    t0 = time.time()
    speeds = tuple(float(v) for v in args.speeds_kmh.split(",")) if args.speeds_kmh else SPEEDS_KMH
    table = calibrate(args.fmu, args.mode, args.processes, speeds_kmh=speeds, tire_file=args.tire_file)
    with open(args.out, "w") as fh:
        json.dump(table, fh, separators=(",", ":"))
        fh.write("\n")
    print(f"wrote {args.out} ({len(table['speeds'])} speeds x {len(table['mu'])} mu x "
          f"{len(table['angles'])} angles) in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

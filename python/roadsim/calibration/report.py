"""The calibration report: results/calibration/<plant>/report.md, curves.png, curves_50kmh.png,
sweeps.json, and a check of the table against held steady states at a sample of points."""
from __future__ import annotations

import json
import os
import platform
import time

import numpy as np

from ..params import estimator_defaults
from . import checks
from .held import held_force
from .run import execute

# Held-state sample: these speeds and μ where the table has them, each at HELD_FRACTIONS of
# the curve's valid range.
HELD_SPEEDS_KMH = (30, 50, 80)
HELD_MUS = (0.4, 1.0)
HELD_FRACTIONS = (0.5, 0.9)
DEG = 180.0 / np.pi


def table_force(table: dict, i: int, j: int, angle: float) -> float:
    """Linear interpolation of curve [i][j] at `angle` (inside its valid range)."""
    ang = np.array(table["angles"])
    f = table["force"][i][j]
    ok = np.array([x is not None for x in f])
    return float(np.interp(angle, ang[ok], np.array([x for x in f if x is not None])))


def held_points(table: dict) -> list:
    pts = []
    for kmh in HELD_SPEEDS_KMH:
        i = int(np.argmin(np.abs(np.array(table["speeds"]) * 3.6 - kmh)))
        if abs(table["speeds"][i] * 3.6 - kmh) > 0.01:
            continue
        for mu in HELD_MUS:
            if mu not in table["mu"]:
                continue
            j = table["mu"].index(mu)
            top = table["maxAngle"][i][j]
            if top is None:
                continue
            for frac in HELD_FRACTIONS:
                pts.append((i, j, round(frac * top, 6)))
    return pts


def coincident(table: dict, i: int, error: float):
    """The table monitor's coincident region of speed row `i` (src/estimator/rack/monitor.rs):
    (top angle, its force, first angle with force ≥ `error`) of the grid run from δ = 0 where
    every curve has data and their spread is at most `error`; None if there is none."""
    f = np.array([[np.nan if x is None else x for x in c] for c in table["force"][i]])
    ok = np.all(np.isfinite(f), axis=0)
    ok[ok] = np.ptp(f[:, ok], axis=0) <= error
    n = int(np.argmin(ok)) if not ok.all() else ok.size  # the run from δ = 0
    if n == 0:
        return None
    mid = 0.5 * (f[:, :n].max(axis=0) + f[:, :n].min(axis=0))
    strong = np.flatnonzero(mid >= error)
    return (table["angles"][n - 1], float(mid[-1]),
            table["angles"][strong[0]] if strong.size else None)


def held_check(spec, fmu_path, table, points, processes=2, scheduler=None, est_params=None):
    """Rows (speed, μ, δ, table force, held force, error, steady) for `points` [(i, j, δ)]."""
    tasks = [(spec, fmu_path, table["speeds"][i], table["mu"][j], d, est_params) for i, j, d in points]
    held = list(execute(_held_task, tasks, processes, scheduler, ordered=True))
    rows = []
    for (i, j, d), h in zip(points, held):
        ft = table_force(table, i, j, d)
        rows.append({"speed": table["speeds"][i], "mu": table["mu"][j], "angle": d, "table": ft,
                     "held": h["force"], "error": ft - h["force"], "steady": h["steady"]})
    return rows


def _held_task(args):
    spec, fmu_path, speed, mu, angle, est_params = args
    return held_force(spec, fmu_path, speed, mu, angle, est_params)


def _plot(table, curves, path, speeds_idx, ncols):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ang = np.array(table["angles"]) * DEG
    n = len(speeds_idx)
    nrows = (n + ncols - 1) // ncols
    width = max(3.2 * ncols, 8.0)  # room for the title with one panel
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, 2.6 * nrows * width / (3.2 * ncols)),
                             squeeze=False, sharex=True)
    cmap = plt.get_cmap("viridis")
    cut = {(c.speed, c.mu): c for c in curves if c.truncations}
    for ax, i in zip(axes.flat, speeds_idx):
        v = table["speeds"][i]
        for j, mu in enumerate(table["mu"]):
            f = np.array([np.nan if x is None else x for x in table["force"][i][j]])
            colour = cmap(j / max(len(table["mu"]) - 1, 1))
            ax.plot(ang, f, color=colour, lw=1.2, label=f"μ {mu:g}")
            c = cut.get((v, mu))
            if c is not None and c.max_angle is not None:
                ax.plot(c.max_angle * DEG, f[np.flatnonzero(np.isfinite(f))[-1]], "x", color=colour, ms=7)
        ax.set_title(f"{v * 3.6:.0f} km/h", fontsize=9)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.supxlabel("|δ| [deg]")
    fig.supylabel("ESO rack force [N]")
    fig.suptitle(f"{table['plant']}: F(δ) per speed (x: sweep truncated by a self-check)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write(out_dir, table, curves, spec, fmu_path, wall, table_path, command="",
          processes=2, scheduler=None, est_params=None, load_before=None) -> str:
    os.makedirs(out_dir, exist_ok=True)
    # The sweeps' record first: the report can be rebuilt from it and the table (`rebuild`).
    with open(os.path.join(out_dir, "sweeps.json"), "w") as fh:
        json.dump({"wall": wall, "command": command, "processes": processes, "scheduler": scheduler,
                   "load_before": load_before, "plant": {"factory": spec.factory, "kwargs": spec.kwargs},
                   "curves": [{k: v for k, v in c.to_dict().items() if k != "force"} for c in curves]},
                  fh, indent=1)
        fh.write("\n")
    t0 = time.time()
    rows = held_check(spec, fmu_path, table, held_points(table), processes, scheduler, est_params)
    held_wall = time.time() - t0
    _plot(table, curves, os.path.join(out_dir, "curves.png"), list(range(len(table["speeds"]))), 5)
    i50 = [i for i, v in enumerate(table["speeds"]) if abs(v * 3.6 - 50) < 0.01]
    if i50:
        _plot(table, curves, os.path.join(out_dir, "curves_50kmh.png"), i50, 1)

    cpu = sum(c.cpu for c in curves)
    cut = [c for c in curves if c.truncations]
    lines = [
        f"# Calibration report: {table['plant']}", "",
        f"- command: `{command}`" if command else f"- plant: `{spec.factory}`",
        f"- table: `{table_path}` (format version {table['version']}, {len(table['speeds'])} speeds × "
        f"{len(table['mu'])} μ × {len(table['angles'])} angles)",
        f"- estimator FMU: `{os.path.basename(fmu_path)}`; machine: {platform.machine()}, "
        f"{os.cpu_count()} cores; load average before the run: "
        f"{'n/a' if load_before is None else f'{load_before:.2f}'}",
        f"- calibration: {wall:.0f} s wall, {cpu:.0f} s CPU in the sweeps "
        f"({len(curves)} sweeps, {'Dask ' + scheduler if scheduler else f'{processes} local processes'})",
        f"- held-state check: {len(rows)} points, {held_wall:.0f} s wall", "",
        "## Truncated sweeps", "",
        f"{len(cut)} of {len(curves)} curves failed a self-check at some angle. Each was re-swept to the "
        "angle reached 0.2 s before the last calm sample; if four such sweeps failed, the lowest failing "
        "top was halved until a sweep passed and then bisected three times (search sweeps). The table "
        "stores the curve up to the highest passing sweep's top and null beyond it (no data: every "
        "attempt failed).", "",
    ]
    if cut:
        lines += ["| v [km/h] | μ | first reason | at δ [deg] | attempts | search sweeps | stored to [deg] |",
                  "|---:|---:|---|---:|---:|---:|---:|"]
        for c in cut:
            first = c.truncations[0]
            top = "no data" if c.max_angle is None else f"{c.max_angle * DEG:.2f}"
            attempts = len(c.truncations) + (c.max_angle is not None)
            # The stored sweep is a search sweep if the search ran (it always lists its
            # bisections). Entries without "step" are from reports before the search existed.
            search = sum(t.get("step", "shrink") != "shrink" for t in c.truncations)
            search += search > 0 and c.max_angle is not None
            lines.append(f"| {c.speed * 3.6:.0f} | {c.mu:g} | {first['reason']} | "
                         f"{first['delta'] * DEG:.2f} | {attempts} | {search} | {top} |")
        lines.append("")
    full = [c for c in curves if c.margins]
    if full:
        lim = {"beta_max": checks.BETA_LIMIT, "beta_rate_max": checks.BETA_RATE_LIMIT,
               "ay_residual_max": checks.AY_SLACK, "delta_error_max": checks.DELTA_ERROR,
               "hold_drift": checks.HOLD_DRIFT}
        lines += ["## Self-check margins of the stored sweeps", "",
                  "The largest value over every stored sweep (after the 0.5 s start) against its limit.", "",
                  "| check | largest | limit |", "|---|---:|---:|"]
        for key, limit in lim.items():
            lines.append(f"| {key} | {max(c.margins[key] for c in full):.4f} | {limit:.4f} |")
        def allowed(c):
            return max(checks.SPEED_DROP * c.speed, checks.SPEED_FLOOR)

        worst = max(full, key=lambda c: c.margins["speed_error_max"] / allowed(c))
        lines += [f"| speed_error_max (worst: {worst.speed * 3.6:.0f} km/h) | "
                  f"{worst.margins['speed_error_max']:.4f} m/s | {allowed(worst):.4f} m/s |", ""]
    lines += ["## Table against held steady states", "",
              "δ ramped in 2 s and held for 20 s; the ESO rackForce averaged over the last 5 s, against the "
              "table interpolated at that δ.", "",
              "| v [km/h] | μ | δ [deg] | table [N] | held [N] | error [N] | steady |",
              "|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['speed'] * 3.6:.0f} | {r['mu']:g} | {r['angle'] * DEG:.2f} | {r['table']:.1f} | "
                     f"{r['held']:.1f} | {r['error']:+.1f} | {'yes' if r['steady'] else 'no'} |")
    if rows:
        lines += ["", f"Largest |error|: {max(abs(r['error']) for r in rows):.1f} N."]
    error = estimator_defaults()["rackTableForceError"]
    lines += ["", "## Coincident region", "",
              f"Where the table monitor can check the table against the car: from δ = 0, every μ curve "
              f"has data and their spread is at most rackTableForceError ({error:g} N); evidence also "
              f"needs the curves' force to be at least that.", "",
              "| v [km/h] | δ range [deg] | force at its top [N] | evidence from δ [deg] |",
              "|---:|---|---:|---:|"]
    for kmh in HELD_SPEEDS_KMH:
        i = int(np.argmin(np.abs(np.array(table["speeds"]) * 3.6 - kmh)))
        if abs(table["speeds"][i] * 3.6 - kmh) > 0.01:
            continue
        c = coincident(table, i, error)
        if c is None:
            lines.append(f"| {kmh} | none | | |")
        else:
            first = "none" if c[2] is None else f"{c[2] * DEG:.2f}"
            lines.append(f"| {kmh} | 0–{c[0] * DEG:.2f} | {c[1]:.0f} | {first} |")
    lines += ["", "## Curves", "", "![F(δ) per speed](curves.png)", ""]
    if i50:
        lines += ["![50 km/h](curves_50kmh.png)", ""]
    with open(os.path.join(out_dir, "report.md"), "w") as fh:
        fh.write("\n".join(lines))
    with open(os.path.join(out_dir, "held.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
        fh.write("\n")
    return os.path.join(out_dir, "report.md")


def rebuild(out_dir: str, table_path: str, fmu_path: str, processes: int = 2) -> str:
    """The report again from its sweeps.json and the table (held-state check re-run)."""
    from . import table as table_file
    from .protocol import PlantSpec
    from .sweep import Curve

    tab = table_file.load(table_path)
    with open(os.path.join(out_dir, "sweeps.json")) as fh:
        rec = json.load(fh)
    index = {(v, mu): (i, j) for i, v in enumerate(tab["speeds"]) for j, mu in enumerate(tab["mu"])}
    curves = []
    for c in rec["curves"]:
        i, j = index[(c["speed"], c["mu"])]
        curves.append(Curve(force=tab["force"][i][j], **c))
    spec = PlantSpec(rec["plant"]["factory"], rec["plant"]["kwargs"])
    return write(out_dir, tab, curves, spec, fmu_path, rec["wall"], table_path, rec["command"],
                 processes, rec["scheduler"], None, rec["load_before"])


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(prog="python -m roadsim.calibration.report",
                                 description="rebuild a calibration report from its sweeps.json and table")
    ap.add_argument("dir")
    ap.add_argument("table")
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    args = ap.parse_args()
    print(rebuild(args.dir, args.table, args.fmu))

"""How well a rack-force table holds between its μ curves: each curve of a probe table (the same
plant calibrated at other μ, e.g. midway between the table's curves) inverted through the table
as the FMU does (monotone cubic in μ at the probe's speed and angle), against the μ it was
swept at.

    python -m roadsim.calibrate --plant roadsim.plants.default:make --speeds 30,50,80 \\
        --mus 0.125,0.175,0.25,0.35,0.45,0.55,0.65,0.75,0.85,0.95 --out probe.json --report none
    python examples/table_between_curves.py resources/rack_table.json probe.json

Per probe μ: the cells (speed, angle) where the table identifies μ, the largest relative μ
error, the largest force error of the table's cubic at the probe's μ, and the cells where the
inversion would be confidently wrong: more than 10 % off while its table-error σ
(`rackTableForceError` × |dμ/dF|) is within the 5 % validity limit (docs/method.md#table-curves).
"""
import argparse
import json

import numpy as np
from scipy.interpolate import PchipInterpolator

FORCE_ERROR = 15.0  # N, the FMU's rackTableForceError default
RESOLUTION = 40.0  # N per RESOLUTION_MU_SPAN of μ, rackForceResolution
RESOLUTION_MU_SPAN = 0.2  # rack_table::RESOLUTION_MU_SPAN
MAX_REL_STD = 0.05  # maxValidRelStd
TOLERANCE = 0.10


def load(path: str):
    t = json.load(open(path))
    force = np.array(t["force"], dtype=float)  # [speed][mu][angle], NaN without data
    return t, force


def invert(mus, f, cubic, force):
    """(μ, dμ/dF) of `force` on the curves `f` (all with data, `cubic` their monotone cubic in
    μ) as the FMU inverts it, or None where the FMU would not identify μ (beyond the curves,
    a bracket closer than RESOLUTION per RESOLUTION_MU_SPAN of μ, curves out of order)."""
    if force < f[0] or force > f[-1] or np.any(np.diff(f) <= 0):
        return None
    j = min(int(np.searchsorted(f, force, side="right")) - 1, len(f) - 2)
    if (f[j + 1] - f[j]) * RESOLUTION_MU_SPAN / (mus[j + 1] - mus[j]) < RESOLUTION:
        return None
    lo, hi = mus[j], mus[j + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cubic(mid) < force else (lo, mid)
    mu = 0.5 * (lo + hi)
    slope = float(cubic.derivative()(mu))
    return (mu, 1.0 / slope) if slope > 0 else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table")
    ap.add_argument("probe")
    args = ap.parse_args()
    table, tf = load(args.table)
    probe, pf = load(args.probe)
    mus = np.array(table["mu"])
    rows = {}
    for pi, v in enumerate(probe["speeds"]):
        si = int(np.argmin(np.abs(np.array(table["speeds"]) - v)))
        if abs(table["speeds"][si] - v) > 1e-3 or probe["angles"] != table["angles"]:
            raise SystemExit(f"probe speed {v} m/s or its angles are not on the table's grid")
        for k, mu_true in enumerate(probe["mu"]):
            row = rows.setdefault(mu_true, dict(cells=0, err=0.0, force=0.0, wrong=0))
            for ai, force in enumerate(pf[pi][k]):
                f = tf[si][:, ai]
                ok = ~np.isnan(f)
                if np.isnan(force) or ok.sum() < 2:
                    continue
                cubic = PchipInterpolator(mus[ok], f[ok])
                got = invert(mus[ok], f[ok], cubic, force)
                if got is None:
                    continue
                mu, dmu_df = got
                err = abs(mu - mu_true) / mu_true
                row["cells"] += 1
                row["err"] = max(row["err"], err)
                row["force"] = max(row["force"], abs(float(cubic(mu_true)) - force))
                row["wrong"] += err > TOLERANCE and FORCE_ERROR * abs(dmu_df) <= MAX_REL_STD * mu
    print(f"table {args.table} (μ {table['mu']}), probe {args.probe} at "
          f"{', '.join(f'{v / (1 / 3.6):.0f}' for v in probe['speeds'])} km/h")
    print("| probe μ | cells | max μ error % | max force error N | confidently wrong cells |")
    print("|---|---|---|---|---|")
    for mu, r in sorted(rows.items()):
        print(f"| {mu:g} | {r['cells']} | {r['err'] * 100:.1f} | {r['force']:.0f} | {r['wrong']} |")


if __name__ == "__main__":
    main()

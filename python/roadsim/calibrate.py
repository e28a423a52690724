"""Rack-force table calibration: `python -m roadsim.calibrate --plant MODULE:FACTORY --out TABLE`.

Calibrates the estimator's rack-force tables F_μ(δ; v) for any vehicle: a Python plant that
implements roadsim.calibration.protocol (`--plant`), or a co-simulation plant FMU with a JSON
map of its variables (`--plant-fmu PLANT.fmu --map MAP.json`). Every sweep is self-checked;
sweeps that lose stability are stopped at the last good angle and the table holds null past it.
See docs/calibration.md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys

from .calibration import run, table
from .calibration.protocol import PlantSpec


def _pairs(items, what):
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"{what} wants NAME=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _floats(text):
    return tuple(float(x) for x in text.split(",")) if text else None


def slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-").lower()[:60] or "plant"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roadsim.calibrate", description=__doc__.split("\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--plant", metavar="MODULE:FACTORY",
                     help="Python plant factory, e.g. roadsim.plants.brush:make")
    src.add_argument("--plant-fmu", metavar="PLANT.fmu", help="co-simulation plant FMU (needs --map)")
    ap.add_argument("--plant-arg", action="append", metavar="KEY=VALUE",
                    help="keyword argument of the factory (JSON value), repeatable")
    ap.add_argument("--map", metavar="MAP.json", help="variable map of --plant-fmu (docs/calibration.md)")
    ap.add_argument("--out", required=True, help="table file to write")
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu", help="the estimator FMU")
    ap.add_argument("--wheelbase", type=float, help="[m] when the plant has no `wheelbase`")
    ap.add_argument("--estimator-param", action="append", metavar="NAME=VALUE",
                    help="estimator FMU parameter for this vehicle, repeatable")
    ap.add_argument("--speeds", help="comma-separated km/h (default 0,5,...,120)")
    ap.add_argument("--mus", help="comma-separated μ (default 0.2,0.3,...,1.0)")
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--scheduler", metavar="ADDRESS", help="run the sweeps on this Dask scheduler")
    ap.add_argument("--report", metavar="DIR",
                    help="report directory (default results/calibration/<plant>/; 'none' for no report)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)

    if args.plant_fmu:
        if not args.map:
            ap.error("--plant-fmu needs --map MAP.json")
        with open(args.map) as fh:
            spec = PlantSpec("fmu:" + os.path.abspath(args.plant_fmu), {"map": json.load(fh)})
    else:
        if args.map:
            ap.error("--map goes with --plant-fmu")
        spec = PlantSpec(args.plant, _pairs(args.plant_arg, "--plant-arg"))
    load = os.getloadavg()[0]
    speeds = _floats(args.speeds) or run.SPEEDS_KMH
    mus = _floats(args.mus) or run.MUS
    est_params = _pairs(args.estimator_param, "--estimator-param")
    tab, curves, wall = run.calibrate(spec, args.fmu, speeds, mus, args.processes, args.scheduler,
                                      args.wheelbase, est_params, progress=not args.quiet)
    table.write(tab, args.out)
    cut = [c for c in curves if c.truncations]
    cpu = sum(c.cpu for c in curves)
    print(f"wrote {args.out} ({len(tab['speeds'])} speeds x {len(tab['mu'])} mu x "
          f"{len(tab['angles'])} angles) in {wall:.0f} s wall, {cpu:.0f} s CPU in the sweeps; "
          f"{len(cut)} of {len(curves)} sweeps truncated")
    for c in cut:
        top = "no data" if c.max_angle is None else f"data to {c.max_angle * 57.29578:.2f} deg"
        print(f"  {c.speed * 3.6:5.1f} km/h mu {c.mu:g}: {c.truncations[0]['reason']} "
              f"at {c.truncations[0]['delta'] * 57.29578:.2f} deg -> {top}")
    if (args.report or "").lower() != "none":
        from .calibration import report

        out_dir = args.report or os.path.join("results", "calibration", slug(tab["plant"]))
        command = "python -m roadsim.calibrate " + " ".join(sys.argv[1:] if argv is None else argv)
        report.write(out_dir, tab, curves, spec, args.fmu, wall, args.out, command, args.processes,
                     args.scheduler, est_params, load)
        print(f"report: {out_dir}/report.md")
    return 0


if __name__ == "__main__":
    code = main()
    if any(a.startswith("--plant-fmu") for a in sys.argv[1:]):
        # A pythonfmu plant leaves Python state in its loaded library that breaks interpreter
        # finalization (heap corruption at exit): all output is written, so end here.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
